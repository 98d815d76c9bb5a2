description: >
  Ablation of the flagship (../proposed.yaml): the dead-zone adaptation off, eta = 0, so
  phi_hat stays at 1 / m_hat(0) = 2 (eq. 22); the robust term K_s* = 101 I kept. One change.
extends: ../proposed.yaml
blocks:
  slave_ctrl: {params: {eta: 0.0}}
