description: >
  Position error based (position-position): each side is a PD on the position error,
  tau_m = K_m (x_s - x_m) + B_m (v_s - v_m), tau_s = K_s (x_m - x_s) + B_s (v_m - v_s).
  The 4-channel scheme with C1 = C_s, C4 = C_m and no force channels (C2 = C3 = 0).
extends: base.yaml
blocks:
  channels:
    params:
      #    x_m     v_m   a_m   x_s     v_s   a_s  f_h  f_e
      K: [[-400.0, -40.0, 0.0, 400.0, 40.0, 0.0, 0.0, 0.0],    # tau_m
          [400.0, 40.0, 0.0, -400.0, -40.0, 0.0, 0.0, 0.0]]    # tau_s
