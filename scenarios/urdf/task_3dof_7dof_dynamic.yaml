description: >
  task_3dof_7dof.yaml with the dynamically consistent null-space projector on the slave
  (null_space_damping, consistency: dynamic): J^+ weighted by the slave's M(q)^-1, so the
  posture PD and the joint damping cause no acceleration of the tool (J M^-1 tau_null = 0),
  where the static projector of the base only exerts no force there (docs/paper-notes.md 22).
extends: task_3dof_7dof.yaml
blocks:
  null_s:
    type: null_space_damping
    params: {n: 7, D: 0.5, consistency: dynamic, urdf: ../robots/arm_7dof.urdf}
connections:
  - slave.q -> null_s.q
