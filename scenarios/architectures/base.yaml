description: >
  Base of the architecture comparison: two 1-DOF devices (master and slave, mass-damper), a
  human hand (a mass-spring-damper pulling the master towards a hand trajectory, plus a chirp
  force to excite the loop), and a wall at 5 cm (the contact block: free motion, then contact).
  The controller is one matrix of channels, [tau_m; tau_s] = K [x_m, v_m, a_m, x_s, v_s, a_s,
  f_h, f_e]: each architecture is a different K (see README.md here). This base has K = 0
  (no teleoperation): it validates and runs, and every variant is a diff of it.
blocks:
  hand_target: {type: constant, params: {value: 0.06}}  # m: 1 cm beyond the wall
  # the hand moves there critically damped, 1 / (0.3 s + 1)^2 (m)
  hand_trajectory: {type: transfer_function, params: {num: [1.0], den: [0.09, 0.6, 1.0]}}
  excitation: {type: chirp, params: {amplitude: 1.0, f0: 0.2, f1: 20.0, duration: 12.0}}  # N
  # the hand: f_h = K_h (x_h - x_m) - B_h v_m - m_h a_m + excitation   (N)
  hand: {type: matrix_gain, params: {K: [[300.0, -300.0, -15.0, -0.3, 1.0]]}}
  master_force: {type: sum, params: {signs: "++"}}         # f_h + tau_m
  master: {type: mass_spring_damper, params: {m: 0.5, b: 2.0}}
  slave_force: {type: sum, params: {signs: "+-"}}          # tau_s - f_e
  slave: {type: mass_spring_damper, params: {m: 0.5, b: 2.0}}
  wall: {type: contact, params: {x_wall: 0.05, k: 3000.0, b: 10.0}}
  env_force: {type: constant, params: {value: 0.0}}         # an external force at the wall
  environment: {type: sum, params: {signs: "++"}}          # f_e: the force the slave applies
  # [tau_m; tau_s] = K [x_m, v_m, a_m, x_s, v_s, a_s, f_h, f_e]   (N per m, N s/m, kg, 1)
  channels:
    type: matrix_gain
    params:
      K: [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
          [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
connections:
  - hand_target.y -> hand_trajectory.u
  - hand_trajectory.y -> hand.u[0]
  - master.q -> hand.u[1]
  - master.qd -> hand.u[2]
  - master.qdd -> hand.u[3]
  - excitation.y -> hand.u[4]
  - hand.y -> master_force.u0
  - channels.y[0] -> master_force.u1
  - master_force.y -> master.f
  - channels.y[1] -> slave_force.u0
  - environment.y -> slave_force.u1
  - slave_force.y -> slave.f
  - slave.q -> wall.q
  - slave.qd -> wall.qd
  - wall.tau -> environment.u0
  - env_force.y -> environment.u1
  - master.q -> channels.u[0]
  - master.qd -> channels.u[1]
  - master.qdd -> channels.u[2]
  - slave.q -> channels.u[3]
  - slave.qd -> channels.u[4]
  - slave.qdd -> channels.u[5]
  - hand.y -> channels.u[6]
  - environment.y -> channels.u[7]
solver:
  step: 0.001
  stop: 12.0
  loops: {mode: iterate}       # the hand's mass and the acceleration channels close loops
record: all
metrics:
  rmse_position: {rmse: [master.q, slave.q], unit: m}       # slave tracking the master
  rmse_force: {rmse: [hand.y, environment.y], unit: N}      # the hand's force against the wall's
plots:
  positions: {signals: [master.q, slave.q, hand_trajectory.y], error: true, ylabel: m}
  forces: {signals: [hand.y, environment.y], error: true, ylabel: N}
transparency:                  # cosim transparency; Z_t = f_h / v_m against Z_e = f_e / v_s
  excitation: excitation.y
  environment_excitation: env_force.y
  f_h: hand.y
  v_m: master.qd
  f_e: environment.y
  v_s: slave.qd
  band: [0.1, 100.0]           # Hz
  initial: {master: {q: 0.055}, slave: {q: 0.055}}   # the operating point: 5 mm into the wall
  window: [2.0, 12.0]          # s: the part of a run (in contact) the estimate from the run uses
