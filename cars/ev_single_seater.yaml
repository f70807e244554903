# mltp reference electric single-seater: 1,200 kg, 230 kW, rear drive (representative of the class,
# not one car). Figures of the class from public sources: Formula E Gen2/Gen3 rules and press kits
# (power 200-250 kW in race mode, wheelbase about 3.0 m, overall width about 1.8 m, 18-inch wheels of
# about 0.33 m loaded radius, 900 kg with driver for Gen2; this file is heavier, as the issue's car);
# a low-downforce aero package (Cl A ~ 2.3 m^2, Cd A ~ 1.2 m^2); treaded all-weather tyres, peak mu
# about 1.35. Ride 3.0 Hz.
# Suspension: double-wishbone corners of the FSAE reference geometry scaled about the wheel centre by
# the wheel radius, placed at (a, +-t/2, R) and (-b, +-t/2, R) of this car (design frame: origin on the
# ground below the CoM, x forward, y left, z up); spring rates for the ride frequency below with the
# tyre in series (motion ratio 0.79), dampers 0.6 of critical in ride. Self-authored, not a real car's.
# Tyre: a self-authored Magic Formula set of the class (peak mu, its fall with load, slip stiffness
# ~18-20 Fz, cornering stiffness ~Ky Fz/rad at Fz0); NOT Tire Test Consortium or supplier data.
name: mltp electric single-seater (representative of the class)
chassis:
  mass_kg: 1200.0
  inertia_kgm2: {xx: 300.0, yy: 1300.0, zz: 1400.0}
  cog_height_m: 0.33
  wheelbase_m: 3.0
  cog_to_front_axle_m: 1.56
  track_front_m: 1.6
  track_rear_m: 1.56
  roll_stiffness_front_share: 0.52
  half_width_m: 0.9
wheels: {radius_m: 0.33, spin_inertia_kgm2: 1.2, mass_kg: 16.0, camber_front_deg: -2.0, camber_rear_deg: -1.0}
steering: {ratio: 10.0, max_steering_wheel_deg: 260.0}
aero: {air_density_kgm3: 1.2, frontal_area_m2: 1.3, cd: 0.92, cl: 1.8, balance: 0.42}
brakes: {balance: 0.6, max_torque_Nm: 6600.0}
powertrain: {max_power_W: 230000.0, max_torque_Nm: 2300.0, drive: rear_open_differential}
tyre:
  Fz0_N: 3000.0
  longitudinal: {pCx1: 1.6, pDx1: 1.38, pDx2: -0.1, pDx3: 2.0, pEx1: 0.3, pKx1: 19.0, pKx3: -0.2}
  lateral: {pCy1: 1.45, pDy1: 1.35, pDy2: -0.1, pDy3: 3.0, pEy1: -0.2, pKy1: 27.5, pKy2: 2.0, pVy3: 0.2}
  combined: {rBx1: 12.0, rBx2: 10.0, rCx1: 1.05, rBy1: 10.0, rBy2: 8.0, rCy1: 1.05}
suspension:
  front:
    left:
      upper_front_m: [1.777, 0.308, 0.434]
      upper_rear_m: [1.343, 0.308, 0.449]
      upper_ball_m: [1.546, 0.713, 0.478]
      lower_front_m: [1.792, 0.236, 0.159]
      lower_rear_m: [1.299, 0.236, 0.166]
      lower_ball_m: [1.567, 0.749, 0.174]
      tie_rod_inner_m: [1.654, 0.236, 0.232]
      tie_rod_outer_m: [1.654, 0.735, 0.232]
      wheel_centre_m: [1.56, 0.8, 0.33]
      spring_chassis_m: [1.56, 0.496, 0.651]
      spring_lower_m: [1.56, 0.67, 0.177]
      rack_gain_m_per_rad: 0.0094
    spring_rate_Npm: 253400.0
    damping_Nspm: 12630.0
  rear:
    left:
      upper_front_m: [-1.223, 0.317, 0.434]
      upper_rear_m: [-1.657, 0.317, 0.449]
      upper_ball_m: [-1.426, 0.7, 0.478]
      lower_front_m: [-1.179, 0.244, 0.159]
      lower_rear_m: [-1.672, 0.244, 0.166]
      lower_ball_m: [-1.447, 0.729, 0.174]
      tie_rod_inner_m: [-1.556, 0.244, 0.217]
      tie_rod_outer_m: [-1.556, 0.722, 0.217]
      wheel_centre_m: [-1.44, 0.78, 0.33]
      spring_chassis_m: [-1.44, 0.491, 0.651]
      spring_lower_m: [-1.44, 0.65, 0.177]
    spring_rate_Npm: 345100.0
    damping_Nspm: 15340.0
  travel_m: [-0.04, 0.06]
  tyre_radial_stiffness_Npm: 250000.0
  tyre_radial_damping_Nspm: 200.0
  knuckle_mass_kg: 0.0
