description: The conventional scheme with noisy force measurements (Figs. 7, 9; Table 3).
extends: [conventional.yaml, fragments/force_noise.yaml]
metrics:
  # the measured torques' RMSE after the start-up (as rmse_tau1/2), and over the whole run
  rmse_tau1_measured: {rmse: ["tau_h_sensor.y[0]", "tau_e_sensor.y[0]"], window: [1.0, null]}
  rmse_tau2_measured: {rmse: ["tau_h_sensor.y[1]", "tau_e_sensor.y[1]"], window: [1.0, null]}
  rmse_tau1_measured_all: {rmse: ["tau_h_sensor.y[0]", "tau_e_sensor.y[0]"]}
  rmse_tau2_measured_all: {rmse: ["tau_h_sensor.y[1]", "tau_e_sensor.y[1]"]}
