description: >
  Position-force (direct force reflection, scenarios/architectures/dfr.yaml) wired through a
  network with no delay: the master's position and velocity go to the slave through one
  channel, the environment's force comes back through another, both with delay 0 (direct
  connections), so the run is architectures/dfr.yaml's. A two-port passivity observer measures
  the energy the teleoperator (master, controllers, channels, slave) takes in from the hand
  and the wall: E >= 0 for a passive teleoperator starting at rest. The 20 and 100 ms
  scenarios change only the delays.
extends: architectures/dfr.yaml
blocks:
  forward: {type: channel, params: {n: 2, delay: 0.0, initial: [0.0, 0.0]}}    # x_m, v_m
  backward: {type: channel, params: {n: 1, delay: 0.0}}                        # f_e
  wall_power: {type: gain, params: {k: -1.0}}     # the wall's force on the slave: -f_e
  energy: {type: passivity_observer, params: {ports: 2, sample_time: 0.001}}  # = solver.step
connections:
  - "master.q -> forward.u[0]"
  - "master.qd -> forward.u[1]"
  - "forward.y[0] -> channels.u[0]"       # the slave side sees the master through it
  - "forward.y[1] -> channels.u[1]"
  - environment.y -> backward.u
  - "backward.y -> channels.u[7]"         # the master side feels the wall through it
  - hand.y -> energy.f1                   # port 1: the hand's force on the master, along v_m
  - master.qd -> energy.v1
  - environment.y -> wall_power.u         # port 2: the wall's force on the slave, along v_s
  - wall_power.y -> energy.f2
  - slave.qd -> energy.v2
metrics:
  energy_min: {min: energy.E, unit: J, better: higher}  # below 0: the teleoperator generated energy
  position_peak: {max_abs: slave.q, unit: m}  # bounded runs stay near the wall (5 cm)
plots:
  energy: {signals: [energy.E], ylabel: J}
# transparency: the base's section (architectures/base.yaml): the channels are exp(-s T) in the
# model, the observer (which no analysed signal depends on) is left out; README.md here
