# Lap-time baselines for `mltp regress` (rewritten by `mltp regress --update`).
cases:
- name: short-dt-40
  config: ../../configs/demo.yaml
  overrides: [mesh.nodes=40, mesh.spacing_m=null]
  model: dt
  expected_s: 8.786806
  tolerance_s: 0.001
- name: short-dt-120-brakes-0.65
  config: ../../configs/demo.yaml
  overrides: [mesh.nodes=120, mesh.spacing_m=null, car.brakes.balance=0.65]
  model: dt
  expected_s: 8.850448
  tolerance_s: 0.001
- name: short-aba-80
  config: ../../configs/demo.yaml
  overrides: [mesh.nodes=80, mesh.spacing_m=null]
  model: aba
  expected_s: 8.855401
  tolerance_s: 0.001
