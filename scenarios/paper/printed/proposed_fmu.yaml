description: >
  proposed.yaml with both plants as FMUs built from fmus/robot2dof (master FMI 2.0, slave
  FMI 3.0), built with gcc on first use. Same metrics as the Python plants.
extends: proposed.yaml
blocks:
  master:
    type: fmu
    params: {plant: robot2dof, fmi_version: 2, parameters: {ext_sign: 1.0}}
    initial: {q: [0.5, 1.5], qd: [0.0, 0.0]}
  slave:
    type: fmu
    params: {plant: robot2dof, fmi_version: 3, parameters: {ext_sign: -1.0}}
    initial: {q: [1.0, 1.0], qd: [0.0, 0.0]}
