description: >
  The paper's proposed scheme (Fig. 2; adaptive master law, eqs 8, 11, 12; adaptive slave law
  with dead-zone compensation, eqs 14-22) on two 7-DOF URDF arms (robots/arm_7dof.urdf,
  gravity on): each controller's regressor is the arm's Slotine-Li regressor, 70 inertial
  parameters started at half their true values (Section 5's choice), gravity included, so
  no separate gravity compensation (the base's urdf_gravity, PD coupling and sums are
  removed). A dead-zone in every slave joint (break-points a fraction of the joint's gravity
  torque), the hand and the wall of base_7dof_pair.yaml as operator and environment, the
  channels C2 = C3 = 1. Gains are the paper's forms scaled per joint with the inertia the
  joint moves (paper-notes 22.4); the other robot's acceleration is not measured (zero), as
  in the flagship.
extends: base_7dof_pair.yaml
blocks:
  error: null
  error_rate: null
  coupling_p: null
  coupling_d: null
  coupling: null
  tau_m: null
  tau_s: null
  g_m: null
  g_s: null
  tau_e: {type: gain, params: {n: 7, k: -1.0}}          # the paper's tau_e = -wall.f
  no_acceleration: {type: constant, params: {n: 7, value: 0.0}}
  master_ctrl:
    type: adaptive_master_ndof
    params:
      robot: ../robots/arm_7dof.urdf
      K_m: [0.5, 1.0, 0.25, 0.5, 0.1, 0.1, 0.1]
      Lambda_m: 1.0
      Gamma_m: 0.1
      C2: 1.0
  slave_ctrl:
    type: adaptive_slave_ndof
    params:
      robot: ../robots/arm_7dof.urdf
      K_s: [10.0, 20.0, 5.0, 10.0, 2.0, 2.0, 0.05]
      K_s_star: [1.0, 2.0, 0.5, 1.0, 0.2, 0.2, 0.02]
      Lambda: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.1]
      Gamma_s: 1.0
      eta: 5.0
      eps: 0.1
      C3: 1.0
      m_hat0: 0.5
  deadzone:
    type: deadzone
    params: {n: 7, b_r: [1.0, 2.0, 0.5, 1.0, 0.2, 0.2, 0.02],
             b_l: [-1.0, -2.0, -0.5, -1.0, -0.2, -0.2, -0.02]}
  slave_torque: {type: sum, params: {n: 7, signs: "++"}}
connections:
  - {to: error.u0, from: null}
  - {to: error.u1, from: null}
  - {to: error_rate.u0, from: null}
  - {to: error_rate.u1, from: null}
  - {to: coupling_p.u, from: null}
  - {to: coupling_d.u, from: null}
  - {to: coupling.u0, from: null}
  - {to: coupling.u1, from: null}
  - {to: g_m.q, from: null}
  - {to: g_s.q, from: null}
  - {to: tau_m.u0, from: null}
  - {to: tau_m.u1, from: null}
  - {to: tau_s.u0, from: null}
  - {to: tau_s.u1, from: null}
  - wall.f -> tau_e.u
  # master side: tau_m of eq. (11)
  - master.q -> master_ctrl.q_m
  - master.qd -> master_ctrl.qd_m
  - slave.q -> master_ctrl.q_s
  - slave.qd -> master_ctrl.qd_s
  - no_acceleration.y -> master_ctrl.qdd_s
  - hand.y -> master_ctrl.tau_h
  - tau_e.y -> master_ctrl.tau_e
  - master_ctrl.tau_m -> master.tau
  # slave side: tau_s = DZ(v) + tau_e + C3 (tau_h - tau_e), eq. (19)
  - slave.q -> slave_ctrl.q_s
  - slave.qd -> slave_ctrl.qd_s
  - master.q -> slave_ctrl.q_m
  - master.qd -> slave_ctrl.qd_m
  - no_acceleration.y -> slave_ctrl.qdd_m
  - hand.y -> slave_ctrl.tau_h
  - tau_e.y -> slave_ctrl.tau_e
  - slave_ctrl.v -> deadzone.v
  - deadzone.tau -> slave_torque.u0
  - slave_ctrl.tau_ff -> slave_torque.u1
  - slave_torque.y -> slave.tau
solver: {step: 0.001, stop: 10.0}
record: all
metrics:
  rmse_q2: {rmse: ["master.q[1]", "slave.q[1]"], unit: rad}
  rmse_q4: {rmse: ["master.q[3]", "slave.q[3]"], unit: rad}
  rmse_q7: {rmse: ["master.q[6]", "slave.q[6]"], unit: rad}
  deadzone_active2: {fraction_outside: {signal: "slave_ctrl.v[1]", band: [-2, 2]}, unit: fraction}
plots:
  shoulder:
    signals: ["target.y[1]", "master.q[1]", "slave.q[1]"]
    title: "joint 2 (shoulder), the wall at 0.6 rad"
    ylabel: "rad"
  wrist:
    signals: ["target.y[6]", "master.q[6]", "slave.q[6]"]
    title: "joint 7 (wrist): hand target, master, slave"
    ylabel: "rad"
