# The model of benchmarks/bench_paper.py, pinned: scenarios/paper/proposed_noise.yaml (which
# extends proposed.yaml and fragments/force_noise.yaml) fully resolved, as scenarios/paper
# read it as of this commit (`cosim run ... ` wrote its scenario.resolved.yaml; stop 20 s).
# Pinned because the paper scenarios may change their modelling reading, while the benchmark's
# hand-written loops (benchmarks/paper_hand_written.py) implement exactly this model: the
# benchmark compares the engines with them on this file, and its checks refuse any other model.
# Edit it only together with those loops. The coupling is set by the benchmark per run.
description: The proposed scheme with noisy force measurements (Figs. 8, 10; Table
  3).
blocks:
  tau_h_star:
    type: expression
    params:
      expr:
      - sin(t)
      - sin(t)
  tau_e_star:
    type: constant
    params:
      n: 2
      value: 0.0
  master:
    type: robot2dof
    params:
      ext_sign: 1.0
    initial:
      q:
      - 0.5
      - 1.5
      qd:
      - 0.0
      - 0.0
  slave:
    type: robot2dof
    params:
      ext_sign: -1.0
    initial:
      q:
      - 1.0
      - 1.0
      qd:
      - 0.0
      - 0.0
  operator:
    type: impedance
    params:
      role: operator
      m: 0.2
      b: 50.0
      k: 1000.0
      x_rest:
      - 0.5
      - 1.5
      mass_term: acceleration
  environment:
    type: impedance
    params:
      role: environment
      m: 0.1
      b: 20.0
      k: 1000.0
      x_rest:
      - 1.0
      - 1.0
      mass_term: acceleration
  master_ctrl:
    type: adaptive_master_controller
    params:
      K_m: 0.01
      Gamma_m: 0.1
      Lambda_m: 1.0
      C2: 1.0
      adaptation_regressor: Y_mr
  C2:
    type: force_channel
    params:
      C: 1.0
  C6:
    type: local_force_feedback
    params:
      gain: -1.0
  master_torque:
    type: sum
    params:
      n: 2
      signs: +++
  slave_ctrl:
    type: adaptive_slave_controller
    params:
      K_s: 10.0
      K_s_star: 10.0
      Gamma_s: 10.0
      eta: 5.0
      eps: 0.1
      Lambda_ts:
      - - 1
        - 1
        - 1
        - 0
      - - 1
        - 1
        - 0
        - 1
      Lambda_s:
      - - 0
        - 0
        - 1
        - 1
      - - 0
        - 0
        - 1
        - 1
      theta_s_star_hat0:
      - 0.03128
      - 0.001445
      - 0.02097
      m_hat0: 0.5
      theta_s0_mode: divide_by_m_hat
  deadzone:
    type: deadzone
    params:
      m_r: 1.0
      m_l: 1.0
      b_r: 15.0
      b_l: -15.0
  C3:
    type: force_channel
    params:
      C: 1.0
  C5:
    type: local_force_feedback
    params:
      gain: 1.0
  slave_torque:
    type: sum
    params:
      n: 2
      signs: +++
  tau_h_sensor:
    type: noise
    params:
      n: 2
      sigma: 0.1
      seed: 1
      sample_time: 0.001
  tau_e_sensor:
    type: noise
    params:
      n: 2
      sigma: 0.1
      seed: 2
      sample_time: 0.001
connections:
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
- master.q -> master_ctrl.q_m
- master.qd -> master_ctrl.qd_m
- slave.q -> master_ctrl.q_s
- slave.qd -> master_ctrl.qd_s
- slave.qdd -> master_ctrl.qdd_s
- tau_h_sensor.y -> C2.tau_h
- tau_e_sensor.y -> C2.tau_e
- tau_h_sensor.y -> C6.tau
- master_ctrl.tau_pos -> master_torque.u0
- C2.y -> master_torque.u1
- C6.y -> master_torque.u2
- master_torque.y -> master.tau
- slave.q -> slave_ctrl.q_s
- slave.qd -> slave_ctrl.qd_s
- master.q -> slave_ctrl.q_m
- master.qd -> slave_ctrl.qd_m
- master.qdd -> slave_ctrl.qdd_m
- slave_ctrl.v -> deadzone.v
- tau_h_sensor.y -> C3.tau_h
- tau_e_sensor.y -> C3.tau_e
- tau_e_sensor.y -> C5.tau
- deadzone.tau -> slave_torque.u0
- C3.y -> slave_torque.u1
- C5.y -> slave_torque.u2
- slave_torque.y -> slave.tau
- operator.tau -> tau_h_sensor.u
- environment.tau -> tau_e_sensor.u
solver:
  step: 0.001
  stop: 20.0
  algorithm: gauss-seidel
  loops:
    mode: iterate
    method: newton
    tolerance: 1.0e-10
    max_iterations: 50
record: all
metrics:
  rmse_q1:
    rmse:
    - master.q[0]
    - slave.q[0]
  rmse_q2:
    rmse:
    - master.q[1]
    - slave.q[1]
  rmse_tau1:
    rmse:
    - operator.tau[0]
    - environment.tau[0]
  rmse_tau2:
    rmse:
    - operator.tau[1]
    - environment.tau[1]
  rmse_tau1_measured:
    rmse:
    - tau_h_sensor.y[0]
    - tau_e_sensor.y[0]
  rmse_tau2_measured:
    rmse:
    - tau_h_sensor.y[1]
    - tau_e_sensor.y[1]
plots:
  positions:
    signals:
    - master.q
    - slave.q
    error: true
    title: joint position
    ylabel: rad
  torques:
    signals:
    - operator.tau
    - environment.tau
    error: true
    title: tau_h (operator) and tau_e (environment)
    ylabel: N m
