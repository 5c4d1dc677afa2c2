# The key of the one lag this project had before SPEC §2 named two.
vehicle: {preset: paper, actuator: {time_constant: 0.02}}
duration: 1
inputs: {constant: [10.976, 0, 0, 0]}
