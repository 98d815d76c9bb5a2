description: >
  Lawrence's 4-channel with the transparency-optimal channels (no local force feedback,
  C5 = C6 = 0): C1 = Z_s + C_s, C4 = Z_m + C_m, C2 = C3 = 1, with Z = m s + b the devices'
  impedances (m 0.5 kg, b 2 N s/m) and C = B + K/s the local PD controllers (K 400 N/m,
  B 40 N s/m). In these signs (tau_m = -C_m v_m + C4 v_s - C2 f_e, tau_s = -C_s v_s + C1 v_m
  + C3 f_h) the operator feels Z_t = Z_e exactly, whatever Z_e (README.md here). C1 and C4
  need the other side's acceleration: the a_m and a_s columns.
extends: base.yaml
blocks:
  channels:
    params:
      #    x_m     v_m   a_m  x_s    v_s   a_s  f_h  f_e
      K: [[-400.0, -40.0, 0.0, 400.0, 42.0, 0.5, 0.0, -1.0],   # tau_m = -C_m v_m + C4 v_s - f_e
          [400.0, 42.0, 0.5, -400.0, -40.0, 0.0, 1.0, 0.0]]    # tau_s = -C_s v_s + C1 v_m + f_h
