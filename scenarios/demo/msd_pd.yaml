description: >
  Demo: a mass-spring-damper (m = 1 kg, b = 0.5 N s/m, k = 4 N/m) positioned by a PD
  controller with a filtered derivative, tracking a sine reference.
blocks:
  ref:   {type: expression, params: {expr: "0.5*sin(2*t)"}}
  ctrl:  {type: pd_controller, params: {Kp: 40, Kd: 8, Tf: 0.01}}
  plant: {type: mass_spring_damper, params: {m: 1.0, b: 0.5, k: 4.0}, initial: {q: 0.2}}
connections:
  - ref.y -> ctrl.r
  - plant.q -> ctrl.q
  - ctrl.f -> plant.f
solver: {step: 0.001, stop: 5.0}
metrics:
  rmse_q: {rmse: [plant.q, ref.y], unit: m}
  max_error_q: {max_abs: [plant.q, ref.y], unit: m}
plots:
  tracking: {signals: [ref.y, plant.q], error: true, title: "position tracking", ylabel: "m"}
