vehicle: paper
duration: 1
limits: {speed: -5}
inputs: {constant: [10.976, 0, 0, 0]}
