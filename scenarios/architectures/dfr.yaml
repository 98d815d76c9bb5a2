description: >
  Direct force reflection (force-position): the slave is a PD on the master's position,
  tau_s = K_s (x_m - x_s) + B_s (v_m - v_s), and the master reflects the environment force,
  tau_m = -f_e. The 4-channel scheme with C1 = C_s, C2 = 1 and C3 = C4 = 0 (no master
  position controller, C_m = 0).
extends: base.yaml
blocks:
  channels:
    params:
      #    x_m    v_m   a_m  x_s     v_s    a_s  f_h  f_e
      K: [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0],        # tau_m
          [400.0, 40.0, 0.0, -400.0, -40.0, 0.0, 0.0, 0.0]]   # tau_s
