# block-style mapping, anchors and an alias: the reader must treat them like flow style
gains:
  phi: &att
    kp: 9
    ki: 1.24
    kd: 0.33
    kf: 0.33
    lambda: 1
    k: 19
    gamma: 1
    eta: 1
    a: 0.8
    b: 0.65
  theta: *att
  psi: {kp: 8, ki: 0.88, kd: 0.13, kf: 0.13, lambda: 3, k: 20, gamma: 1, eta: 1, a: 0.8, b: 0.65}
  z: {kp: 10, ki: 1.05, kd: 0.11, kf: 0.11, lambda: 2, k: 20, gamma: 1, eta: 1, a: 0.8, b: 0.65}
  x: {kp: 5.5, ki: 0.86, kd: 0.66, kf: 0.66, lambda: 2, k: 20, gamma: 1, eta: 1, a: 1, b: 0.65}
  y: {kp: 6, ki: 0.86, kd: 0.66, kf: 0.66, lambda: 2, k: 20, gamma: 1, eta: 1, a: 1e-3, b: 0.999}
