description: >
  dfr_20ms.yaml made passive as a two-port with delay (Ryu, Artigas and Preusche's time-domain
  passivity network), with the slave's coupling force reflected instead of the wall's (in
  free motion DFR reflects no force, so the master port takes in no energy and a passive
  network could not move the slave; in contact the two forces agree): a tdpn_controller at
  each port, the master's (the reflected force, v_m) and the slave's (the PD's force, v_s). Each port's input energy travels to the
  other side with the signals (a third element forward, a second back), and each port adds a
  damper whenever it would give out more energy than the other side has put in: the
  teleoperator cannot generate energy, whatever the delay.
extends: dfr_20ms.yaml
blocks:
  forward: {params: {n: 3, initial: [0.0, 0.0, 0.0]}}    # x_m, v_m, E_in of the master port
  backward: {params: {n: 2, initial: [0.0, 0.0]}}        # f_e, E_in of the slave port
  pc_m: {type: tdpn_controller, params: {sample_time: 0.001}}   # = solver.step
  pc_s: {type: tdpn_controller, params: {sample_time: 0.001}}
  tau_s_in: {type: gain, params: {k: -1.0}}    # the slave port's f: -tau_s, along v_s
  tau_s_out: {type: gain, params: {k: -1.0}}   # tau_s = -f_out = tau_s - alpha v_s
connections:
  - "pc_m.E_in -> forward.u[2]"
  - {to: backward.u, from: null}
  - "tau_s_out.y -> backward.u[0]"      # the slave's coupling force, reflected (not f_e)
  - "pc_s.E_in -> backward.u[1]"
  # the master port: tau_m = -f_out, f the reflected force, E_ref the slave port's input energy
  - "backward.y[0] -> pc_m.f"
  - master.qd -> pc_m.v
  - "backward.y[1] -> pc_m.E_ref"
  - "pc_m.f_out -> channels.u[7]"
  # the slave port: the PD's force through the damper, E_ref the master port's input energy
  - "channels.y[1] -> tau_s_in.u"
  - tau_s_in.y -> pc_s.f
  - slave.qd -> pc_s.v
  - "forward.y[2] -> pc_s.E_ref"
  - pc_s.f_out -> tau_s_out.u
  - tau_s_out.y -> slave_force.u0
metrics:
  alpha_peak_m: {max: pc_m.alpha, unit: N s/m}  # the dampers' largest values
  alpha_peak_s: {max: pc_s.alpha, unit: N s/m}
plots:
  damping: {signals: [pc_m.alpha, pc_s.alpha], ylabel: N s/m}
