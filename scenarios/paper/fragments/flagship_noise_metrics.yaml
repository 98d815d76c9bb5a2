description: >
  Fragment (not a scenario on its own): the measured torques' RMSE of a noisy scenario in the
  flagship's reading, after the start-up transient as the flagship's rmse_tau1/2 (window
  [1 s, end]), and over the whole run (*_all); extended after fragments/force_noise.yaml,
  whose whole-run rmse_tau*_measured it replaces, so every noisy scenario of that reading
  (proposed_noise, conventional_noise, ablations/*_noise) means the same by the same name.
metrics:
  rmse_tau1_measured: {rmse: ["tau_h_sensor.y[0]", "tau_e_sensor.y[0]"], window: [1.0, null], unit: N m}
  rmse_tau2_measured: {rmse: ["tau_h_sensor.y[1]", "tau_e_sensor.y[1]"], window: [1.0, null], unit: N m}
  rmse_tau1_measured_all: {rmse: ["tau_h_sensor.y[0]", "tau_e_sensor.y[0]"], unit: N m}
  rmse_tau2_measured_all: {rmse: ["tau_h_sensor.y[1]", "tau_e_sensor.y[1]"], unit: N m}
