description: >
  dfr_0ms.yaml with a round trip of 100 ms: 50 ms each way (50 steps at h = 1 ms).
extends: dfr_0ms.yaml
blocks:
  forward: {params: {delay: 0.05, buffer: 58}}     # buffer: the packets in flight (delay/h + 8)
  backward: {params: {delay: 0.05, buffer: 58}}
