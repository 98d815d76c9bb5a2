description: >
  Demo: msd_pd.yaml's PD controller sampled at 1 kHz (sample_time 1 ms, a zero-order hold on
  its force) on the same mass-spring-damper stepped at 0.1 ms. At each sample instant the
  controller reads the plant's position of that instant; between samples its force holds.
  Recorded once per sample (record_every: 10), as msd_pd.yaml records once per step.
extends: msd_pd.yaml
blocks:
  ctrl: {type: pd_controller, params: {Kp: 40, Kd: 8, Tf: 0.01}, sample_time: 0.001}
solver: {step: 0.0001, stop: 5.0, record_every: 10}
