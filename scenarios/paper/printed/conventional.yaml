description: >
  The paper's comparison: the same 4-channel wiring and plants as proposed.yaml, with the
  slave's adaptive controller replaced by a conventional adaptive controller that handles the
  dynamic uncertainty only (no dead-zone compensation). The paper does not define it; this is
  the Slotine-Li slave counterpart of the master law (blocks/conventional_controller.py,
  docs/paper-notes.md).
extends: proposed.yaml
blocks:
  slave_ctrl:
    type: conventional_slave_controller
    params:
      variant: slotine_li
      K: 10.0
      Gamma: 10.0
      Lambda: 1.0
      theta_hat0: [0.03128, 0.001445, 0.02097]
