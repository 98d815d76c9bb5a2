description: >
  Position error based on the 2-DOF base: per joint tau_m = K (q_s - q_m) + B (qd_s - qd_m),
  tau_s = K (q_m - q_s) + B (qd_m - qd_s), K 400 N m/rad, B 20 N m s/rad; the slave's
  command loses 15 N m to the dead-zone, which nothing compensates.
extends: base_2dof.yaml
blocks:
  channels:
    params:
      #   q_m1  q_m2  qd_m1 qd_m2 a_m  a_m  q_s1  q_s2  qd_s1 qd_s2 a_s  a_s  th  th  te  te
      K: [[-400, 0, -20, 0, 0, 0, 400, 0, 20, 0, 0, 0, 0, 0, 0, 0],
          [0, -400, 0, -20, 0, 0, 0, 400, 0, 20, 0, 0, 0, 0, 0, 0],
          [400, 0, 20, 0, 0, 0, -400, 0, -20, 0, 0, 0, 0, 0, 0, 0],
          [0, 400, 0, 20, 0, 0, 0, -400, 0, -20, 0, 0, 0, 0, 0, 0]]
