description: conventional_tuned.yaml with noisy force measurements (../fragments/force_noise.yaml), for the paired sweeps of docs/ablations.md.
extends: [conventional_tuned.yaml, ../fragments/force_noise.yaml, ../fragments/flagship_noise_metrics.yaml]
