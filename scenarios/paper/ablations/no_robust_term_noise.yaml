description: no_robust_term.yaml with noisy force measurements (../fragments/force_noise.yaml), for the paired sweeps of docs/ablations.md.
extends: [no_robust_term.yaml, ../fragments/force_noise.yaml, ../fragments/flagship_noise_metrics.yaml]
