# The shipped demo: the FSAE reference car on the short 3D sector (banked corner and a slope).
# `make demo` solves it and writes results/demo.h5.
car: ../cars/fsae.yaml
track: ../tracks/short.yaml
model: dt
mesh:
  spacing_m: 1.5          # the paper used about 1 m (78,000 double-track variables on 2 km)
  placement: curvature    # denser nodes where the centre line bends
  curvature_weight: 0.5
  degree: 3
  scheme: radau
  road: surface
start:
  speed_mps: 15.0
objective:                # the default is 1e-2 (see README); the short-sector tests and baselines are measured at 1e-3
  steer_rate_weight: 1.0e-3
  torque_rate_weight: 1.0e-3
solver:
  linear_solver: mumps
  tol: 1.0e-6
