# mltp reference road car: 1,500 kg, 150 kW, rear drive, no downforce (representative of a sporty
# saloon, not one car). Public figures of the class: 1,400-1,600 kg, 130-180 kW, wheelbase about
# 2.75 m, overall width about 1.82 m, Cd about 0.30 on 2.2 m^2, 17-inch wheels of about 0.32 m
# loaded radius, road tyres with peak mu about 1.0. Soft springs (ride 1.5 Hz), long travel.
# Suspension: double-wishbone corners of the FSAE reference geometry scaled about the wheel centre by
# the wheel radius, placed at (a, +-t/2, R) and (-b, +-t/2, R) of this car (design frame: origin on the
# ground below the CoM, x forward, y left, z up); spring rates for the ride frequency below with the
# tyre in series (motion ratio 0.79), dampers 0.6 of critical in ride. Self-authored, not a real car's.
# Tyre: a self-authored Magic Formula set of the class (peak mu, its fall with load, slip stiffness
# ~18-20 Fz, cornering stiffness ~Ky Fz/rad at Fz0); NOT Tire Test Consortium or supplier data.
name: mltp road car (representative of the class)
chassis:
  mass_kg: 1500.0
  inertia_kgm2: {xx: 550.0, yy: 2300.0, zz: 2500.0}
  cog_height_m: 0.52
  wheelbase_m: 2.75
  cog_to_front_axle_m: 1.32
  track_front_m: 1.56
  track_rear_m: 1.57
  roll_stiffness_front_share: 0.6
  half_width_m: 0.91
wheels: {radius_m: 0.32, spin_inertia_kgm2: 1.1, mass_kg: 22.0, camber_front_deg: -1.0, camber_rear_deg: -1.5}
steering: {ratio: 15.0, max_steering_wheel_deg: 500.0}
aero: {air_density_kgm3: 1.2, frontal_area_m2: 2.2, cd: 0.3, cl: 0.0, balance: 0.5}
brakes: {balance: 0.65, max_torque_Nm: 6500.0}
powertrain: {max_power_W: 150000.0, max_torque_Nm: 3500.0, drive: rear_open_differential}
tyre:
  Fz0_N: 4000.0
  longitudinal: {pCx1: 1.6, pDx1: 1.05, pDx2: -0.08, pDx3: 2.0, pEx1: 0.3, pKx1: 18.0, pKx3: -0.2}
  lateral: {pCy1: 1.45, pDy1: 1.0, pDy2: -0.08, pDy3: 3.0, pEy1: -0.2, pKy1: 21.25, pKy2: 2.0, pVy3: 0.2}
  combined: {rBx1: 12.0, rBx2: 10.0, rCx1: 1.05, rBy1: 10.0, rBy2: 8.0, rCy1: 1.05}
suspension:
  front:
    left:
      upper_front_m: [1.531, 0.303, 0.421]
      upper_rear_m: [1.109, 0.303, 0.435]
      upper_ball_m: [1.306, 0.696, 0.463]
      lower_front_m: [1.545, 0.233, 0.154]
      lower_rear_m: [1.067, 0.233, 0.161]
      lower_ball_m: [1.327, 0.731, 0.168]
      tie_rod_inner_m: [1.411, 0.233, 0.225]
      tie_rod_outer_m: [1.411, 0.717, 0.225]
      wheel_centre_m: [1.32, 0.78, 0.32]
      spring_chassis_m: [1.32, 0.485, 0.632]
      spring_lower_m: [1.32, 0.654, 0.171]
      rack_gain_m_per_rad: 0.0061
    spring_rate_Npm: 60100.0
    damping_Nspm: 5950.0
  rear:
    left:
      upper_front_m: [-1.219, 0.336, 0.421]
      upper_rear_m: [-1.641, 0.336, 0.435]
      upper_ball_m: [-1.416, 0.708, 0.463]
      lower_front_m: [-1.177, 0.266, 0.154]
      lower_rear_m: [-1.655, 0.266, 0.161]
      lower_ball_m: [-1.437, 0.736, 0.168]
      tie_rod_inner_m: [-1.542, 0.266, 0.211]
      tie_rod_outer_m: [-1.542, 0.729, 0.211]
      wheel_centre_m: [-1.43, 0.785, 0.32]
      spring_chassis_m: [-1.43, 0.504, 0.632]
      spring_lower_m: [-1.43, 0.659, 0.171]
    spring_rate_Npm: 61300.0
    damping_Nspm: 5770.0
  travel_m: [-0.07, 0.09]
  tyre_radial_stiffness_Npm: 250000.0
  tyre_radial_damping_Nspm: 200.0
  knuckle_mass_kg: 0.0
