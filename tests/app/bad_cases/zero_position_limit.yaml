vehicle: paper
duration: 1
limits: {position_error: 0, speed: 30}
inputs: {constant: [10.976, 0, 0, 0]}
