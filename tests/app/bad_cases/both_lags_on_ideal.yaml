# Ideal rotors with a motor lag take Omega-bar from the lagged thrust; a speed lag as well is ambiguous.
vehicle: {preset: paper, actuator: {kind: ideal, motor_lag: 0.02, speed_lag: 0.02}}
duration: 1
inputs: {constant: [10.976, 0, 0, 0]}
