description: >
  The flagship (scenarios/paper/proposed.yaml: the proposed scheme in the reading under which
  the slave's dead-zone acts) with the slave robot swapped for TwoLinkArm.fmu, an FMU from
  "another tool" (build it first: `python examples/foreign_robot/build.py`): a port map, its
  parameters under its own names, and tau_s - tau_e summed in front of the FMU (it has no
  external-torque input). The flagship needs no acceleration of either robot (the cross
  accelerations are zero there), so nothing stands in for the missing acceleration output.
  A co-simulation FMU is held over the communication step, and the flagship's stiff start
  diverges under held plants at h >= 0.5 ms (docs/paper-notes.md, section 16): this file
  runs at h = 0.25 ms, where the swap gives the native flagship's co-simulation run exactly
  and its monolithic run's positions to 0.4 % (examples/foreign_robot/README.md).
extends: paper/proposed.yaml
blocks:
  slave:
    type: fmu
    params:
      path: TwoLinkArm.fmu
      parameters: {arm.J1: 0.16256, arm.J2: 0.14194}   # the flagship's alpha1, alpha3
      ports:
        tau: [joint1.tau, joint2.tau]
        q: [joint1.phi, joint2.phi]
        qd: [joint1.w, joint2.w]
    initial: {q: [1.0, 1.0], qd: [0.0, 0.0]}
  # M qdd + C qd = tau_s - tau_e (eq. 2): one torque input, so the sum goes in front
  slave_input: {type: sum, params: {n: 2, signs: "+-"}}
connections:
  - {to: slave.tau_ext, from: null}
  - slave_torque.y -> slave_input.u0
  - environment.tau -> slave_input.u1
  - slave_input.y -> slave.tau
solver:
  step: 0.00025
