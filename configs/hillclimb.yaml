# The FSAE car on the 2 km 3D hill-climb (grades of +/-15 %, crest, banked hairpin, chicane).

car: ../cars/fsae.yaml
track: ../tracks/hillclimb.yaml
model: dt
mesh:
  spacing_m: 1.5          # about the paper's density (1.3 m)
  placement: curvature    # denser nodes where the centre line bends
  curvature_weight: 0.5
  degree: 3
  scheme: radau
  road: surface
start:
  speed_mps: 15.0
objective:
  steer_rate_weight: 1.0e-2
  torque_rate_weight: 1.0e-2
solver:
  linear_solver: mumps
  tol: 1.0e-6
