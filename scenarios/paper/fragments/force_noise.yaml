description: >
  Fragment (not a scenario on its own): Gaussian noise on the force measurements tau_h and
  tau_e that the controllers and force channels use. The plants and the metrics see the true
  forces; the *_measured metrics compare the measured ones.
blocks:
  tau_h_sensor: {type: noise, params: {n: 2, sigma: 0.1, seed: 1, sample_time: 0.001}}
  tau_e_sensor: {type: noise, params: {n: 2, sigma: 0.1, seed: 2, sample_time: 0.001}}
connections:
  - operator.tau -> tau_h_sensor.u
  - environment.tau -> tau_e_sensor.u
  - tau_h_sensor.y -> C2.tau_h
  - tau_e_sensor.y -> C2.tau_e
  - tau_h_sensor.y -> C6.tau
  - tau_h_sensor.y -> C3.tau_h
  - tau_e_sensor.y -> C3.tau_e
  - tau_e_sensor.y -> C5.tau
metrics:
  rmse_tau1_measured: {rmse: ["tau_h_sensor.y[0]", "tau_e_sensor.y[0]"], unit: N m}
  rmse_tau2_measured: {rmse: ["tau_h_sensor.y[1]", "tau_e_sensor.y[1]"], unit: N m}
  # the noise is held over each 1 ms sample, so the slave's command v jumps at every sample:
  # the chord between samples is not the signal there; the held (left-point) fraction is
  # the fraction of the samples outside the band (docs/paper-notes.md, section 13)
  deadzone_active1:
    fraction_outside: {signal: "slave_ctrl.v[0]", band: [-15, 15]}
    weight: samples
  deadzone_active2:
    fraction_outside: {signal: "slave_ctrl.v[1]", band: [-15, 15]}
    weight: samples
