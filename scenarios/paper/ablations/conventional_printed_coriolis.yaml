description: >
  Ablation of ../conventional.yaml: the printed Coriolis matrix in both robots and both
  controllers (docs/paper-notes.md, section 1), as proposed_printed_coriolis.yaml.
extends: ../conventional.yaml
blocks:
  master: {params: {coriolis: printed}}
  slave: {params: {coriolis: printed}}
  master_ctrl: {params: {coriolis: printed}}
  slave_ctrl: {params: {coriolis: printed}}
