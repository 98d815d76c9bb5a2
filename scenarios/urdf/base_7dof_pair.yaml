description: >
  Base for joint-space teleoperation of two URDF arms of the same kind: two 7-DOF arms
  (robots/arm_7dof.urdf, gravity on), each with its gravity compensated (urdf_gravity), a hand
  pulling the master's joints towards a slow trajectory (a spring-damper per joint, the
  operator's force model), a wall in the slave's shoulder joint (joint 2 at 0.6 rad), and a
  joint-space PD coupling of the two: tau_c = Kp (q_m - q_s) + Kd (qd_m - qd_s),
  tau_m = g_m(q_m) - tau_c, tau_s = g_s(q_s) + tau_c. Gains per joint, scaled with the
  least inertia each joint moves (joints 1 and 3 turn an arm that can stand straight up, a
  few 0.01 kg m^2), so RK4 at 1 ms stays far inside its stability limit. Variants
  replace the coupling blocks (coupling_p, coupling_d) or the controllers' sums.

blocks:
  # the operator's intended motion (rad): from the start pose 0.3, joint 2 towards the wall
  target:
    type: expression
    params:
      expr: ["0.3 + 0.2*sin(0.7*t)", "0.3 + 0.4*sin(0.5*t)", "0.3 + 0.2*sin(0.6*t)",
             "0.3 - 0.3*sin(0.5*t)", "0.3 + 0.2*sin(0.8*t)", "0.3 + 0.2*sin(0.9*t)",
             "0.3 + 0.2*sin(t)"]
  master:
    type: urdf_robot
    params: {urdf: ../robots/arm_7dof.urdf, external_torque: true}
    initial: {q: 0.3}
  slave:
    type: urdf_robot
    params: {urdf: ../robots/arm_7dof.urdf, external_torque: true}
    initial: {q: 0.3}
  g_m: {type: urdf_gravity, params: {urdf: ../robots/arm_7dof.urdf}}
  g_s: {type: urdf_gravity, params: {urdf: ../robots/arm_7dof.urdf}}

  # the hand on the master: tau_h = K_h (target - q_m) - B_h qd_m (N m)
  hand_error: {type: sum, params: {n: 7, signs: "+-"}}
  hand_k: {type: gain, params: {n: 7, k: [25, 50, 12.5, 25, 5, 5, 0.5]}}
  hand_b: {type: gain, params: {n: 7, k: [-0.5, -5, -0.25, -2.5, -0.25, -0.25, -0.0125]}}
  hand: {type: sum, params: {n: 7, signs: "++"}}

  # joint-space PD coupling (N m/rad, N m s/rad)
  error: {type: sum, params: {n: 7, signs: "+-"}}
  error_rate: {type: sum, params: {n: 7, signs: "+-"}}
  coupling_p: {type: gain, params: {n: 7, k: [100, 200, 50, 100, 20, 20, 2]}}
  coupling_d: {type: gain, params: {n: 7, k: [2, 20, 1, 10, 1, 1, 0.05]}}
  coupling: {type: sum, params: {n: 7, signs: "++"}}
  tau_m: {type: sum, params: {n: 7, signs: "+-"}}
  tau_s: {type: sum, params: {n: 7, signs: "++"}}

  # the environment: a wall in the slave's joint 2 at 0.6 rad (others out of reach)
  wall:
    type: contact
    params: {n: 7, x_wall: [10, 0.6, 10, 10, 10, 10, 10], k: 2000.0, b: 20.0}

connections:
  - target.y -> hand_error.u0
  - master.q -> hand_error.u1
  - hand_error.y -> hand_k.u
  - master.qd -> hand_b.u
  - hand_k.y -> hand.u0
  - hand_b.y -> hand.u1
  - hand.y -> master.tau_ext
  - master.q -> error.u0
  - slave.q -> error.u1
  - master.qd -> error_rate.u0
  - slave.qd -> error_rate.u1
  - error.y -> coupling_p.u
  - error_rate.y -> coupling_d.u
  - coupling_p.y -> coupling.u0
  - coupling_d.y -> coupling.u1
  - master.q -> g_m.q
  - slave.q -> g_s.q
  - g_m.tau -> tau_m.u0
  - coupling.y -> tau_m.u1
  - g_s.tau -> tau_s.u0
  - coupling.y -> tau_s.u1
  - tau_m.y -> master.tau
  - tau_s.y -> slave.tau
  - slave.q -> wall.q
  - slave.qd -> wall.qd
  - wall.f -> slave.tau_ext

solver: {step: 0.001, stop: 5.0}
