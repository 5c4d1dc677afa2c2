vehicle: paper
duration: 50000
inputs: {constant: [10.976, 0, 0, 0]}
