description: >
  conventional.yaml with both plants as FMUs built from fmus/robot2dof (master FMI 2.0, slave
  FMI 3.0). Same metrics as the Python plants.
extends: [conventional.yaml, proposed_fmu.yaml]
