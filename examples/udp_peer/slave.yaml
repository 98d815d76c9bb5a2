description: >
  Bench example (issue 25): the master device is an external process (examples/udp_peer/peer.py,
  a simulated 1-DOF haptic device under an operator's hand) joined over UDP at 1 kHz in real
  time. This scenario is the slave side: a 1-DOF slave (m = 0.5 kg, b = 2 N s/m) tracks the
  device's position with a PD controller and touches a wall at x = 0.03 m (k = 2000 N/m); the
  PD's force, reflected (f_fb = -f_pd), goes back to the device. Ports: the device sends
  (q_m, qd_m) to 127.0.0.1:47102, this scenario sends f_fb to 127.0.0.1:47101.
blocks:
  device: {type: udp_in, params: {n: 2, port: 47102, timeout: 0.5, stale: hold}}
  ctrl:   {type: pd_controller, params: {Kp: 400, Kd: 10, Tf: 0.01}}
  slave:  {type: mass_spring_damper, params: {m: 0.5, b: 2.0, k: 0.0}}
  wall:   {type: contact, params: {x_wall: 0.03, k: 2000.0, b: 5.0}}
  total:  {type: sum, params: {signs: "++"}}
  reflect: {type: gain, params: {k: -1.0}}
  feedback: {type: udp_out, params: {n: 1, port: 47101}}
connections:
  - device.y[0] -> ctrl.r
  - slave.q -> ctrl.q
  - slave.q -> wall.q
  - slave.qd -> wall.qd
  - ctrl.f -> total.u0
  - wall.f -> total.u1
  - total.y -> slave.f
  - ctrl.f -> reflect.u
  - reflect.y -> feedback.u
solver: {step: 0.001, stop: 5.0, real_time: 1.0}
metrics:
  rmse_tracking: {rmse: [slave.q, 'device.y[0]'], unit: m}
  max_age: {max: device.age, unit: steps}
  lost: {final: device.lost}
plots:
  positions: {signals: ['device.y[0]', slave.q], title: "device (peer) and slave positions", ylabel: "m"}
  forces: {signals: [reflect.y, wall.f], title: "force fed back to the device, wall force on the slave", ylabel: "N", ylim_after: 0.2}
  age: {signals: [device.age, device.lost], title: "device datagrams: age of the newest (steps), lost (count)", ylabel: "steps, count"}
