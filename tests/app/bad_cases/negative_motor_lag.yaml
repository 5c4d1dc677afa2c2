vehicle: {preset: paper, actuator: {motor_lag: -0.01}}
duration: 1
inputs: {constant: [10.976, 0, 0, 0]}
