description: >
  proposed_foreign.yaml with the slave's acceleration taken from the FMU itself instead of a
  filtered derivative: TwoLinkArm offers fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder
  1), and `output_derivatives: {qdd: qd}` makes the port qdd = d(qd)/dt at each communication
  point, computed by the FMU from the torque set there (so it is in the algebraic loop, as the
  twin's qdd output is). No lag, no gain error: the metrics are the twin's to the loop
  tolerance (examples/foreign_robot/README.md).
extends: proposed_foreign.yaml
blocks:
  slave:
    params:
      output_derivatives: {qdd: qd}
  slave_acc: null
connections:
  - {to: slave_acc.u, from: null}
  - slave.qdd -> environment.qdd
  - slave.qdd -> master_ctrl.qdd_s
