description: proposed_printed_coriolis.yaml with noisy force measurements (../fragments/force_noise.yaml), for the paired sweeps of docs/ablations.md.
extends: [proposed_printed_coriolis.yaml, ../fragments/force_noise.yaml, ../fragments/flagship_noise_metrics.yaml]
