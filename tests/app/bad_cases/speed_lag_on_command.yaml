# SPEC §2: a `command` actuator's speeds follow its lagged command; a speed lag has no meaning there.
vehicle: {preset: crazyflie2, actuator: {motor_lag: 0.03, speed_lag: 0.02}}
duration: 1
inputs: {constant: [0.265, 0, 0, 0]}
