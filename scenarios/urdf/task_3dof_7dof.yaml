description: >
  Task-space teleoperation with different kinematics (issue 24): the 3-DOF haptic master
  (robots/haptic_3dof.urdf) drives the 7-DOF slave (robots/arm_7dof.urdf) through their
  end-effectors. Forward kinematics and position Jacobians of both (task_kinematics), the
  slave's target twice the master's displacement (position scaling alpha = 2), a Cartesian PD
  on the slave's tool, its force reflected to the stylus scaled by beta = 0.05, both mapped to
  joint torques by J^T f (jacobian_transpose); the slave's posture PD of the base, and a joint
  damping, projected into the null space of its Jacobian (null_space_damping), so they exert
  no force at the tool. Gravity compensated on both (urdf_gravity, from the base).
extends: base_3dof_7dof.yaml
blocks:
  fk_m:
    type: task_kinematics
    params: {urdf: ../robots/haptic_3dof.urdf, link: stylus, q0: 0.3}
  fk_s:
    type: task_kinematics
    params: {urdf: ../robots/arm_7dof.urdf, link: tool, q0: 0.3}
  coupling:
    type: cartesian_coupling
    params: {alpha: 2.0, beta: 0.05, K_p: 2000.0, K_d: 100.0}
  jt_s: {type: jacobian_transpose, params: {n: 7}}
  jt_m: {type: jacobian_transpose, params: {n: 3}}
  posture_pd: {type: sum, params: {n: 7, signs: "++"}}
  null_s: {type: null_space_damping, params: {n: 7, D: 0.5}}
  tau_m: {type: sum, params: {n: 3, signs: "++"}}
connections:
  - master.q -> fk_m.q
  - master.qd -> fk_m.qd
  - slave.q -> fk_s.q
  - slave.qd -> fk_s.qd
  - fk_m.dx -> coupling.dx_m
  - fk_m.xd -> coupling.xd_m
  - fk_s.dx -> coupling.dx_s
  - fk_s.xd -> coupling.xd_s
  # the slave: gravity + J_s^T f_s + the posture PD in the null space
  - fk_s.J -> jt_s.J
  - coupling.f_s -> jt_s.f
  - slave_p.y -> posture_pd.u0
  - slave_d.y -> posture_pd.u1
  - fk_s.J -> null_s.J
  - slave.qd -> null_s.qd
  - posture_pd.y -> null_s.tau0
  - jt_s.tau -> tau_s.u1
  - null_s.tau -> tau_s.u2
  # the master: gravity + J_m^T f_m (the reflected force)
  - fk_m.J -> jt_m.J
  - coupling.f_m -> jt_m.f
  - g_m.tau -> tau_m.u0
  - jt_m.tau -> tau_m.u1
  - tau_m.y -> master.tau
record: all
metrics:
  rmse_x: {rmse: ["coupling.x_d[0]", "fk_s.dx[0]"], unit: m}
  rmse_y: {rmse: ["coupling.x_d[1]", "fk_s.dx[1]"], unit: m}
  rmse_z: {rmse: ["coupling.x_d[2]", "fk_s.dx[2]"], unit: m}
plots:
  tool: {signals: [coupling.x_d, fk_s.dx], error: true, elements: axis,
         title: "slave tool displacement and its target 2 dx_m", ylabel: "m"}
