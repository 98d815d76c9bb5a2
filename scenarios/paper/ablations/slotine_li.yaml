description: >
  Ablation: the flagship with the Slotine-Li law of printed/conventional.yaml as the slave
  controller (blocks/conventional_controller.py, variant slotine_li: v = -K s + Y_sr
  theta_hat, no dead-zone compensation at all; docs/paper-notes.md, section 6), the other
  reading of "conventional". Everything else as ../proposed.yaml.
extends: ../proposed.yaml
blocks:
  slave_ctrl:
    type: conventional_slave_controller
    params:
      variant: slotine_li
      K: 10.0
      Gamma: 10.0
      Lambda: 1.0
      theta_hat0: [0.03128, 0.001445, 0.02097]
      substeps: 10
