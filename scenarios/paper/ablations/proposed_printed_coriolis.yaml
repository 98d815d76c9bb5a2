description: >
  Ablation of the flagship (../proposed.yaml): the printed Coriolis matrix (Section 5,
  Appendix) in both robots and both controllers instead of the one derived from M
  (docs/paper-notes.md, section 1). One change (made in the four blocks that must agree).
extends: ../proposed.yaml
blocks:
  master: {params: {coriolis: printed}}
  slave: {params: {coriolis: printed}}
  master_ctrl: {params: {coriolis: printed}}
  slave_ctrl: {params: {coriolis: printed}}
