description: >
  Ablation of the flagship (../proposed.yaml): the robust term off, K_s* = 0 (eq. 20); the
  dead-zone adaptation (eta = 5, eq. 22) kept. One change.
extends: ../proposed.yaml
blocks:
  slave_ctrl: {params: {K_s_star: 0.0}}
