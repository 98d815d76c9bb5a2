description: >
  Ablation: the conventional law (../conventional.yaml: eta = 0, K_s* = 0) without its
  phi_hat E_s term either (phi_hat = 0 from the start and never adapted), i.e. the proposed
  slave law with every part of its dead-zone compensation removed: v = -K_s s_s + Y_s
  theta_hat_s. ../conventional.yaml keeps phi_hat E_s with phi_hat frozen at 2, a fixed
  compensation (docs/paper-notes.md, section 17).
extends: ../conventional.yaml
blocks:
  slave_ctrl: {initial: {phi_hat: [0.0]}}
