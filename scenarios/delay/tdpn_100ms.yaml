description: >
  tdpn_20ms.yaml with 50 ms each way (100 ms round trip).
extends: tdpn_20ms.yaml
blocks:
  forward: {params: {delay: 0.05, buffer: 58}}
  backward: {params: {delay: 0.05, buffer: 58}}
