description: >
  dfr_20ms.yaml with a passivity controller (Hannaford and Ryu) on the master's port: it
  observes the energy the reflected force takes from the master, sum f_r v_m dT with f_r the
  delayed wall force, and adds a damper alpha v_m to f_r whenever that energy would go
  negative, so the master feels tau_m = -(f_r + alpha v_m) and the force-reflection port never
  gives the master more energy than it took. The slave side (a PD on the delayed master
  position) is left as it is: see README.md here for what that leaves of the two-port's energy.
extends: dfr_20ms.yaml
blocks:
  pc: {type: passivity_controller, params: {sample_time: 0.001}}   # = solver.step; no alpha_max
connections:
  - backward.y -> pc.f                    # f_r: the reflected force, along v_m
  - master.qd -> pc.v
  - "pc.f_out -> channels.u[7]"           # tau_m = -f_out = -(f_r + alpha v_m)
metrics:
  pc_energy_min: {min: pc.E, unit: J, better: higher}  # the master's port, with the damper: >= 0
plots:
  damping: {signals: [pc.alpha], ylabel: N s/m}
