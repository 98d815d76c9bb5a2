description: >
  The flagship: the paper's proposed scheme (Fig. 2; adaptive master controller, eqs 8, 11,
  12; adaptive slave controller with dead-zone compensation, eqs 14-22; Section 5 values) in
  the reading under which the slave's actuator dead-zone acts (docs/paper-notes.md, section
  17). A diff of printed/proposed.yaml, the reading closest to the printed text, where the
  slave's command never leaves the dead band and the two schemes cannot differ. Here: the
  springs' rest positions at 0; the hand's and the environment's masses folded into the
  robots' inertias, so the force sensors see the spring-damper part only; no cross
  accelerations in the controllers; the slave law with a nonsingular Lambda_ts and the K_s*
  the gain condition after (20) needs.
extends: printed/proposed.yaml
blocks:
  # the hand (m_h = 0.2) and the environment (m_e = 0.1) move with the robots: their masses
  # are part of M's diagonal (M = [[alpha1, .], [., alpha3]], Section 5), not of the sensors'
  master: {params: {alpha1: 0.26256, alpha3: 0.24194}}
  slave: {params: {alpha1: 0.16256, alpha3: 0.14194}}
  # Table 1's springs and dampers pulling towards 0 (rest positions are not given)
  operator: {params: {x_rest: [0.0, 0.0], mass_term: none}}
  environment: {params: {x_rest: [0.0, 0.0], mass_term: none}}
  # the other robot's acceleration (qdd_s in qdd_mr, qdd_m in E_s) is not measured: zero
  no_acceleration: {type: constant, params: {n: 2, value: 0.0}}
  slave_ctrl:
    params:
      K_s_star: 101.0                        # the gain condition after (20): paper-notes 3, 4
      Lambda_ts: [[1, 0, 1, 0], [0, 1, 0, 1]]  # A = I: s_s = dqd_s + dq_s, paper-notes 8
      Lambda_s: [[0, 0, 1, 0], [0, 0, 0, 1]]
      substeps: 10                           # 0.1 ms RK4 steps for the stiff start (1 ms out)
connections:
  - {to: operator.qdd, from: null}
  - {to: environment.qdd, from: null}
  - no_acceleration.y -> master_ctrl.qdd_s
  - no_acceleration.y -> slave_ctrl.qdd_m
metrics:
  # the torque headline after the start-up transient (the springs pull 500-1500 N m at t = 0,
  # and the first ~50 ms carry nearly all of a whole-run torque RMSE): [1, 20] s
  rmse_tau1: {rmse: ["operator.tau[0]", "environment.tau[0]"], window: [1.0, null], unit: N m}
  rmse_tau2: {rmse: ["operator.tau[1]", "environment.tau[1]"], window: [1.0, null], unit: N m}
  # over the whole run, the start-up included
  rmse_tau1_all: {rmse: ["operator.tau[0]", "environment.tau[0]"], unit: N m}
  rmse_tau2_all: {rmse: ["operator.tau[1]", "environment.tau[1]"], unit: N m}
