description: >
  Base for task-space teleoperation with different kinematics: a Phantom-like 3-DOF haptic
  master (robots/haptic_3dof.urdf) moved by a hand (a spring-damper per joint towards a slow
  trajectory), and a 7-DOF slave (robots/arm_7dof.urdf) holding its start posture with a
  joint PD, both with their gravity compensated (urdf_gravity). Nothing couples them yet:
  a variant adds the Cartesian coupling (forward kinematics, Jacobians, J^T force mapping)
  and replaces the slave's posture PD (slave_p, slave_d) or feeds it.

blocks:
  target:
    type: expression
    params: {expr: ["0.3 + 0.3*sin(0.5*t)", "0.3 + 0.2*sin(0.7*t)", "0.3 - 0.2*sin(0.9*t)"]}
  master:
    type: urdf_robot
    params: {urdf: ../robots/haptic_3dof.urdf, external_torque: true}
    initial: {q: 0.3}
  g_m: {type: urdf_gravity, params: {urdf: ../robots/haptic_3dof.urdf}}
  hand_error: {type: sum, params: {n: 3, signs: "+-"}}
  hand_k: {type: gain, params: {n: 3, k: 0.2}}
  hand_b: {type: gain, params: {n: 3, k: -0.002}}
  hand: {type: sum, params: {n: 3, signs: "++"}}

  slave:
    type: urdf_robot
    params: {urdf: ../robots/arm_7dof.urdf, external_torque: true}
    initial: {q: 0.3}
  g_s: {type: urdf_gravity, params: {urdf: ../robots/arm_7dof.urdf}}
  posture: {type: constant, params: {n: 7, value: 0.3}}
  posture_error: {type: sum, params: {n: 7, signs: "+-"}}
  slave_p: {type: gain, params: {n: 7, k: [100, 200, 50, 100, 20, 20, 2]}}
  slave_d: {type: gain, params: {n: 7, k: [-2, -20, -1, -10, -1, -1, -0.05]}}
  tau_s: {type: sum, params: {n: 7, signs: "+++"}}

connections:
  - target.y -> hand_error.u0
  - master.q -> hand_error.u1
  - hand_error.y -> hand_k.u
  - master.qd -> hand_b.u
  - hand_k.y -> hand.u0
  - hand_b.y -> hand.u1
  - hand.y -> master.tau_ext
  - master.q -> g_m.q
  - g_m.tau -> master.tau
  - posture.y -> posture_error.u0
  - slave.q -> posture_error.u1
  - posture_error.y -> slave_p.u
  - slave.qd -> slave_d.u
  - slave.q -> g_s.q
  - g_s.tau -> tau_s.u0
  - slave_p.y -> tau_s.u1
  - slave_d.y -> tau_s.u2
  - tau_s.y -> slave.tau

solver: {step: 0.001, stop: 5.0}
