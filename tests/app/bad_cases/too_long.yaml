vehicle: paper
duration: 200000
inputs: {constant: [10.976, 0, 0, 0]}
