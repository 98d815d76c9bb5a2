description: >
  The paper's proposed scheme (Fig. 2): adaptive master controller (eqs 8, 11, 12) and
  adaptive slave controller with dead-zone compensation (eqs 14-22) in the 4-channel
  architecture, 2-DOF rehabilitation robots, dead-zone +-15 on the slave, Section 5 values
  (Tables 1 and 2), read as closely to the printed text as it allows (printed Lambda_ts and
  K_s* = 10 I, spring rest positions where the robots start, the impedances' masses in the
  sensed torques, the cross accelerations in both controllers). Choices the paper leaves
  open are documented in docs/paper-notes.md. In this reading the slave's command never
  leaves the dead band (deadzone_active = 0): the flagship, ../proposed.yaml, is the
  reading in which it does (paper-notes 17).

blocks:
  # exogenous torques (Section 5); sin(t), not the printed sin(0.1 t): see paper-notes
  tau_h_star: {type: expression, params: {expr: ["sin(t)", "sin(t)"]}}
  tau_e_star: {type: constant, params: {n: 2, value: 0.0}}

  # plants, eqs (1) and (2)
  master:
    type: robot2dof
    params: {ext_sign: 1.0}              # M qdd + C qd = tau_m + tau_h
    initial: {q: [0.5, 1.5], qd: [0.0, 0.0]}
  slave:
    type: robot2dof
    params: {ext_sign: -1.0}             # M qdd + C qd = tau_s - tau_e
    initial: {q: [1.0, 1.0], qd: [0.0, 0.0]}

  # operator and environment: second-order impedances, Table 1
  operator:
    type: impedance
    # rest positions where the robots start (x_rest: 0 is the alternative: see paper-notes)
    params: {role: operator, m: 0.2, b: 50.0, k: 1000.0, x_rest: [0.5, 1.5],
             mass_term: acceleration}
  environment:
    type: impedance
    params: {role: environment, m: 0.1, b: 20.0, k: 1000.0, x_rest: [1.0, 1.0],
             mass_term: acceleration}

  # master side of Fig. 2: adaptive position control + C2 + local force feedback C6
  master_ctrl:
    type: adaptive_master_controller
    params: {K_m: 0.01, Gamma_m: 0.1, Lambda_m: 1.0, C2: 1.0, adaptation_regressor: Y_mr}
  C2: {type: force_channel, params: {C: 1.0}}
  C6: {type: local_force_feedback, params: {gain: -1.0}}       # the -tau_h of (11)
  master_torque: {type: sum, params: {n: 2, signs: "+++"}}     # tau_m, eq. (11)

  # slave side of Fig. 2: adaptive position control + dead-zone + C3 + local feedback C5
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
  deadzone: {type: deadzone, params: {m_r: 1.0, m_l: 1.0, b_r: 15.0, b_l: -15.0}}
  C3: {type: force_channel, params: {C: 1.0}}
  C5: {type: local_force_feedback, params: {gain: 1.0}}        # the +tau_e of (19)
  slave_torque: {type: sum, params: {n: 2, signs: "+++"}}      # tau_s, eq. (19)

connections:
  # operator on the master, environment on the slave
  - master.q -> operator.q
  - master.qd -> operator.qd
  - master.qdd -> operator.qdd
  - tau_h_star.y -> operator.tau_star
  - operator.tau -> master.tau_ext
  - slave.q -> environment.q
  - slave.qd -> environment.qd
  - slave.qdd -> environment.qdd
  - tau_e_star.y -> environment.tau_star
  - environment.tau -> slave.tau_ext

  # master controller: the slave's acceleration enters qdd_mr (the algebraic loop)
  - master.q -> master_ctrl.q_m
  - master.qd -> master_ctrl.qd_m
  - slave.q -> master_ctrl.q_s
  - slave.qd -> master_ctrl.qd_s
  - slave.qdd -> master_ctrl.qdd_s
  - operator.tau -> C2.tau_h
  - environment.tau -> C2.tau_e
  - operator.tau -> C6.tau
  - master_ctrl.tau_pos -> master_torque.u0
  - C2.y -> master_torque.u1
  - C6.y -> master_torque.u2
  - master_torque.y -> master.tau

  # slave controller: the master's acceleration enters E_s
  - slave.q -> slave_ctrl.q_s
  - slave.qd -> slave_ctrl.qd_s
  - master.q -> slave_ctrl.q_m
  - master.qd -> slave_ctrl.qd_m
  - master.qdd -> slave_ctrl.qdd_m
  - slave_ctrl.v -> deadzone.v
  - operator.tau -> C3.tau_h
  - environment.tau -> C3.tau_e
  - environment.tau -> C5.tau
  - deadzone.tau -> slave_torque.u0
  - C3.y -> slave_torque.u1
  - C5.y -> slave_torque.u2
  - slave_torque.y -> slave.tau

solver:
  step: 0.001
  stop: 20.0
  algorithm: gauss-seidel
  loops: {mode: iterate, method: newton, tolerance: 1.0e-10, max_iterations: 50}

record: all

metrics:
  # how much the dead-zone acts: the fraction of the run the slave's command is outside it
  deadzone_active1: {fraction_outside: {signal: "slave_ctrl.v[0]", band: [-15, 15]}, unit: fraction}
  deadzone_active2: {fraction_outside: {signal: "slave_ctrl.v[1]", band: [-15, 15]}, unit: fraction}
  rmse_q1: {rmse: ["master.q[0]", "slave.q[0]"], unit: rad}
  rmse_q2: {rmse: ["master.q[1]", "slave.q[1]"], unit: rad}
  rmse_tau1: {rmse: ["operator.tau[0]", "environment.tau[0]"], unit: N m}
  rmse_tau2: {rmse: ["operator.tau[1]", "environment.tau[1]"], unit: N m}

plots:
  positions: {signals: [master.q, slave.q], error: true, title: "joint position",
              ylabel: "rad", elements: joint}
  torques: {signals: [operator.tau, environment.tau], error: true,
            title: "tau_h (operator) and tau_e (environment)", ylabel: "N m", elements: joint,
            ylim_after: 1.0}
