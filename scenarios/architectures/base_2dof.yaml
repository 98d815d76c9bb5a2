description: >
  The 2-DOF base: the paper's robots (Section 5), its operator (Table 1: a hand of 0.2, 50,
  1000 pulling the master towards targets 0.01 rad beyond the starting point, plus a chirp) and
  its actuator dead-zone on the slave (+-15 N m), with a wall 0.005 rad from the start on each
  joint (contact: Table 1's environment, 1000 N m/rad, 20 N m s/rad, in contact only; its
  mass, 0.1, rides with the slave's tool). The
  controller is one matrix of channels, [tau_m; tau_s] = K [q_m, qd_m, qdd_m, q_s, qd_s,
  qdd_s, tau_h, tau_e] (2 elements each); the slave's command goes through the dead-zone.
  K = 0 here; peb_2dof.yaml and adaptive_4ch.yaml are diffs of this file. The motions are
  as small as Section 5's: with the operator 0.03 rad away the paper's controllers diverge
  (docs/paper-notes.md).
blocks:
  excitation: {type: chirp, params: {n: 2, amplitude: 0.5, f0: 0.2, f1: 20.0, duration: 12.0}}
  operator:
    type: impedance
    params: {role: operator, m: 0.2, b: 50.0, k: 1000.0, x_rest: [0.51, 1.51],
             mass_term: acceleration}
  master:
    type: robot2dof
    params: {ext_sign: 1.0}               # M qdd + C qd = tau_m + tau_h
    initial: {q: [0.5, 1.5], qd: [0.0, 0.0]}
  slave:
    type: robot2dof
    params: {ext_sign: -1.0}              # M qdd + C qd = tau_s - tau_e
    initial: {q: [0.5, 1.5], qd: [0.0, 0.0]}
  wall: {type: contact, params: {n: 2, x_wall: [0.505, 1.505], k: 1000.0, b: 20.0}}
  env_force: {type: constant, params: {n: 2, value: 0.0}}
  # the environment's mass (Table 1, 0.1) rides with the slave's tool: m_e qdd_s
  env_mass: {type: gain, params: {n: 2, k: 0.1}}
  environment: {type: sum, params: {n: 2, signs: "+++"}}   # tau_e: the slave on the wall
  deadzone: {type: deadzone, params: {m_r: 1.0, m_l: 1.0, b_r: 15.0, b_l: -15.0}}
  channels:
    type: matrix_gain
    params:
      K: [[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
          [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
          [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
          [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]]
connections:
  - master.q -> operator.q
  - master.qd -> operator.qd
  - master.qdd -> operator.qdd
  - excitation.y -> operator.tau_star
  - operator.tau -> master.tau_ext
  - slave.q -> wall.q
  - slave.qd -> wall.qd
  - wall.tau -> environment.u0
  - env_force.y -> environment.u1
  - slave.qdd -> env_mass.u
  - env_mass.y -> environment.u2
  - environment.y -> slave.tau_ext
  - "master.q -> channels.u[0:2]"
  - "master.qd -> channels.u[2:4]"
  - "master.qdd -> channels.u[4:6]"
  - "slave.q -> channels.u[6:8]"
  - "slave.qd -> channels.u[8:10]"
  - "slave.qdd -> channels.u[10:12]"
  - "operator.tau -> channels.u[12:14]"
  - "environment.y -> channels.u[14:16]"
  - "channels.y[0:2] -> master.tau"
  - "channels.y[2:4] -> deadzone.v"
  - deadzone.tau -> slave.tau
solver:
  step: 0.001
  stop: 12.0
  loops: {mode: iterate}
record: all
metrics:
  rmse_q1: {rmse: ["master.q[0]", "slave.q[0]"], unit: rad}
  rmse_q2: {rmse: ["master.q[1]", "slave.q[1]"], unit: rad}
  rmse_tau1: {rmse: ["operator.tau[0]", "environment.y[0]"], unit: N m}
  rmse_tau2: {rmse: ["operator.tau[1]", "environment.y[1]"], unit: N m}
plots:
  positions: {signals: [master.q, slave.q], error: true, ylabel: rad, elements: joint}
  torques: {signals: [operator.tau, environment.y], error: true, ylabel: N m, elements: joint}
transparency:
  excitation: excitation.y
  environment_excitation: env_force.y
  f_h: operator.tau
  v_m: master.qd
  f_e: environment.y
  v_s: slave.qd
  band: [0.1, 100.0]
  initial: {master: {q: [0.506, 1.506]}, slave: {q: [0.506, 1.506]}}
  window: [2.0, 12.0]
