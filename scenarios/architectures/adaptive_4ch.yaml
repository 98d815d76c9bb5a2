description: >
  The paper's proposed scheme (Fig. 2) on the 2-DOF base: the adaptive master controller
  (eqs 8, 11, 12) with the force channel C2 and local force feedback C6, and the adaptive
  slave controller with dead-zone compensation (eqs 14-22) with C3 and C5, Table 2's gains
  (as scenarios/paper/proposed.yaml). The diff replaces the channel matrix by these blocks;
  as in the paper, C3 and C5 add to the slave's torque after the dead-zone.
extends: base_2dof.yaml
blocks:
  channels: null
  master_ctrl:
    type: adaptive_master_controller
    params: {K_m: 0.01, Gamma_m: 0.1, Lambda_m: 1.0, C2: 1.0, adaptation_regressor: Y_mr}
  C2: {type: force_channel, params: {C: 1.0}}
  C6: {type: local_force_feedback, params: {gain: -1.0}}       # the -tau_h of (11)
  master_torque: {type: sum, params: {n: 2, signs: "+++"}}     # tau_m, eq. (11)
  slave_ctrl:
    type: adaptive_slave_controller
    params:
      K_s: 10.0
      K_s_star: 10.0
      Gamma_s: 10.0
      eta: 5.0
      eps: 0.1
      Lambda_ts: [[1, 1, 1, 0], [1, 1, 0, 1]]
      Lambda_s: [[0, 0, 1, 1], [0, 0, 1, 1]]
      theta_s_star_hat0: [0.03128, 0.001445, 0.02097]
      m_hat0: 0.5
      theta_s0_mode: divide_by_m_hat
  C3: {type: force_channel, params: {C: 1.0}}
  C5: {type: local_force_feedback, params: {gain: 1.0}}        # the +tau_e of (19)
  slave_torque: {type: sum, params: {n: 2, signs: "+++"}}      # tau_s, eq. (19)
connections:
  # the channel matrix is gone: its inputs with it
  - {to: "channels.u[0:2]", from: null}
  - {to: "channels.u[2:4]", from: null}
  - {to: "channels.u[4:6]", from: null}
  - {to: "channels.u[6:8]", from: null}
  - {to: "channels.u[8:10]", from: null}
  - {to: "channels.u[10:12]", from: null}
  - {to: "channels.u[12:14]", from: null}
  - {to: "channels.u[14:16]", from: null}
  # master side
  - master.q -> master_ctrl.q_m
  - master.qd -> master_ctrl.qd_m
  - slave.q -> master_ctrl.q_s
  - slave.qd -> master_ctrl.qd_s
  - slave.qdd -> master_ctrl.qdd_s
  - operator.tau -> C2.tau_h
  - environment.y -> C2.tau_e
  - operator.tau -> C6.tau
  - master_ctrl.tau_pos -> master_torque.u0
  - C2.y -> master_torque.u1
  - C6.y -> master_torque.u2
  - master_torque.y -> master.tau
  # slave side: the controller's command through the dead-zone, then C3 and C5
  - slave.q -> slave_ctrl.q_s
  - slave.qd -> slave_ctrl.qd_s
  - master.q -> slave_ctrl.q_m
  - master.qd -> slave_ctrl.qd_m
  - master.qdd -> slave_ctrl.qdd_m
  - slave_ctrl.v -> deadzone.v
  - operator.tau -> C3.tau_h
  - environment.y -> C3.tau_e
  - environment.y -> C5.tau
  - deadzone.tau -> slave_torque.u0
  - C3.y -> slave_torque.u1
  - C5.y -> slave_torque.u2
  - slave_torque.y -> slave.tau
