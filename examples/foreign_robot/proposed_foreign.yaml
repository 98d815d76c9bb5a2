description: >
  The paper's scenario as printed/proposed_fmu.yaml, with the slave robot swapped for an FMU
  from "another tool" (examples/foreign_robot/TwoLinkArm.fmu: build it first with
  `python examples/foreign_robot/build.py`). Its variables have other names (joint1.tau,
  joint1.phi, joint1.w, ...), it takes the joint torques only (no external torque input) and
  gives angles and rates only (no acceleration output). So: a port map; the environment's
  torque subtracted from the slave's command in a sum block in front of the FMU (eq. 2:
  M qdd + C qd = tau_s - tau_e); and the slave's acceleration, which the environment's mass
  term and the master controller's qdd_s need, from a dirty derivative of the rate,
  s / (T s + 1) with T = 10 ms: at low frequency it lags the acceleration by T and, under
  co-simulation at h = 1 ms (Gauss-Seidel: it integrates the FMU's new rate held over the
  step), has the gain (h/T) / (exp(h/T) - 1) = 0.95 ~ 1 - h/(2T); keep T >> h. The metrics
  are within 0.25 % of the twin's (examples/foreign_robot/README.md).
extends: paper/printed/proposed_fmu.yaml
blocks:
  slave:
    type: fmu
    params:
      plant: null
      fmi_version: null
      parameters: null
      path: TwoLinkArm.fmu
      ports:
        tau: [joint1.tau, joint2.tau]
        q: [joint1.phi, joint2.phi]
        qd: [joint1.w, joint2.w]
    initial: {q: [1.0, 1.0], qd: [0.0, 0.0]}
  # M qdd + C qd = tau_s - tau_e (eq. 2): the FMU has one torque input, so the sum goes in front
  slave_input: {type: sum, params: {n: 2, signs: "+-"}}
  # the slave's acceleration, which the FMU does not give: qdd ~ s / (T s + 1) qd, lag T
  slave_acc: {type: first_order, params: {n: 2, T: 0.01, mode: derivative}}
connections:
  - {to: slave.tau_ext, from: null}
  - slave_torque.y -> slave_input.u0
  - environment.tau -> slave_input.u1
  - slave_input.y -> slave.tau
  - slave.qd -> slave_acc.u
  - slave_acc.y -> environment.qdd
  - slave_acc.y -> master_ctrl.qdd_s
solver:
  coupling: cosimulation
