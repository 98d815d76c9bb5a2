description: The conventional scheme with noisy force measurements (Figs. 7, 9; Table 3).
extends: [conventional.yaml, fragments/force_noise.yaml, fragments/flagship_noise_metrics.yaml]
