description: >
  dfr_20ms.yaml with wave variables (Niemeyer and Slotine): the channels carry waves, not
  the master's motion and the wall's force. wave_m turns the master's velocity and the
  backward wave it receives into the force on the master and the forward wave; wave_s turns
  the forward wave it receives and the slave controller's force f_s into the velocity
  command v_d and the backward wave; the slave's PD tracks v_d and its integral x_d.
extends: dfr_20ms.yaml
blocks:
  forward: {params: {n: 1, initial: [0.0]}}     # u, the forward wave
  wave_m: {type: wave_master, params: {b: 40.0}}  # N s/m
  wave_s: {type: wave_slave, params: {b: 40.0}}
  x_d: {type: integrator}                        # m: the slave's position command
  channels:
    params:
      #    x_d    v_d   a_m  x_s     v_s    a_s  f_h  f_e
      K: [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],               # unused: wave_m.f
          [400.0, 40.0, 0.0, -400.0, -40.0, 0.0, 0.0, 0.0]]         # tau_s = f_s
connections:
  - master.qd -> wave_m.v_m
  - backward.y -> wave_m.w
  - wave_m.f -> master_force.u1           # the force on the master, in place of -f_e
  - "wave_m.u -> forward.u[0]"
  - {to: "forward.u[1]", from: null}
  - forward.y -> wave_s.u
  - "channels.y[1] -> wave_s.f_s"         # the slave controller's force, along v_d
  - wave_s.w -> backward.u
  - wave_s.v_d -> x_d.u
  - "x_d.y -> channels.u[0]"
  - "wave_s.v_d -> channels.u[1]"
  - "environment.y -> channels.u[7]"      # as in the base (its column is 0)
