description: >
  Ablation: the conventional law (../conventional.yaml) with its feedback gain raised from
  Table 2's K_s = 10 I to 500 I, the best of a scan over K_s (docs/ablations.md): how much of
  the proposed scheme's advantage a stiffer conventional law recovers.
extends: ../conventional.yaml
blocks:
  slave_ctrl: {params: {K_s: 500.0}}
