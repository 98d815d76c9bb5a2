description: >
  dfr_0ms.yaml with a round trip of 20 ms: 10 ms each way (10 steps at h = 1 ms).
extends: dfr_0ms.yaml
blocks:
  forward: {params: {delay: 0.01, buffer: 18}}     # buffer: the packets in flight (delay/h + 8)
  backward: {params: {delay: 0.01, buffer: 18}}
