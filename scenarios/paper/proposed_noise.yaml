description: The flagship with noisy force measurements (Figs. 8, 10; Table 3).
extends: [proposed.yaml, fragments/force_noise.yaml, fragments/flagship_noise_metrics.yaml]
