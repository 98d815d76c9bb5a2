description: >
  Joint-space teleoperation of two 7-DOF URDF arms (base_7dof_pair.yaml as it is): the hand
  moves the master for 20 s, the PD coupling drags the slave along, and the slave's shoulder
  (joint 2) meets the wall at 0.6 rad on each swing: the master is held back there
  by the coupling, which the hand feels as the wall's reaction.
extends: base_7dof_pair.yaml
solver: {step: 0.001, stop: 20.0}
metrics:
  rmse_q2: {rmse: ["master.q[1]", "slave.q[1]"], unit: rad}
  rmse_q4: {rmse: ["master.q[3]", "slave.q[3]"], unit: rad}
  max_q2_slave: {max: "slave.q[1]", unit: rad}
plots:
  shoulder:
    signals: ["target.y[1]", "master.q[1]", "slave.q[1]"]
    title: "joint 2 (shoulder): hand target, master, slave; wall at 0.6 rad"
    ylabel: "rad"
  elbow:
    signals: ["target.y[3]", "master.q[3]", "slave.q[3]"]
    title: "joint 4 (elbow): hand target, master, slave"
    ylabel: "rad"
