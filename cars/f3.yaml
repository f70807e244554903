# mltp reference Formula 3-class car: 650 kg with driver, 200 kW, rear drive, high downforce
# (representative of the class, not one car). Public figures of the class: FIA F3 cars weigh about
# 670 kg with driver, wheelbase about 2.8 m, overall width about 1.85 m, 13-inch slicks of about
# 0.30 m loaded radius; this file takes the issue's 200 kW and a high-downforce package
# (Cl A ~ 2.9 m^2, Cd A ~ 1.0 m^2). Ride 3.6 Hz on stiff springs, as the downforce needs.
# Suspension: double-wishbone corners of the FSAE reference geometry scaled about the wheel centre by
# the wheel radius, placed at (a, +-t/2, R) and (-b, +-t/2, R) of this car (design frame: origin on the
# ground below the CoM, x forward, y left, z up); spring rates for the ride frequency below with the
# tyre in series (motion ratio 0.79), dampers 0.6 of critical in ride. Self-authored, not a real car's.
# Tyre: a self-authored Magic Formula set of the class (peak mu, its fall with load, slip stiffness
# ~18-20 Fz, cornering stiffness ~Ky Fz/rad at Fz0); NOT Tire Test Consortium or supplier data.
name: mltp Formula 3-class car (representative of the class)
chassis:
  mass_kg: 650.0
  inertia_kgm2: {xx: 120.0, yy: 600.0, zz: 680.0}
  cog_height_m: 0.28
  wheelbase_m: 2.8
  cog_to_front_axle_m: 1.4
  track_front_m: 1.55
  track_rear_m: 1.5
  roll_stiffness_front_share: 0.55
  half_width_m: 0.925
wheels: {radius_m: 0.3, spin_inertia_kgm2: 0.9, mass_kg: 12.0, camber_front_deg: -3.0, camber_rear_deg: -1.5}
steering: {ratio: 11.0, max_steering_wheel_deg: 240.0}
aero: {air_density_kgm3: 1.2, frontal_area_m2: 1.1, cd: 0.9, cl: 2.6, balance: 0.42}
brakes: {balance: 0.6, max_torque_Nm: 4400.0}
powertrain: {max_power_W: 200000.0, max_torque_Nm: 2000.0, drive: rear_open_differential}
tyre:
  Fz0_N: 1700.0
  longitudinal: {pCx1: 1.6, pDx1: 1.62, pDx2: -0.12, pDx3: 2.0, pEx1: 0.3, pKx1: 20.0, pKx3: -0.2}
  lateral: {pCy1: 1.45, pDy1: 1.6, pDy2: -0.12, pDy3: 3.0, pEy1: -0.2, pKy1: 31.25, pKy2: 2.0, pVy3: 0.2}
  combined: {rBx1: 12.0, rBx2: 10.0, rCx1: 1.05, rBy1: 10.0, rBy2: 8.0, rCy1: 1.05}
suspension:
  front:
    left:
      upper_front_m: [1.597, 0.328, 0.395]
      upper_rear_m: [1.203, 0.328, 0.408]
      upper_ball_m: [1.387, 0.696, 0.434]
      lower_front_m: [1.611, 0.262, 0.145]
      lower_rear_m: [1.163, 0.262, 0.151]
      lower_ball_m: [1.407, 0.729, 0.158]
      tie_rod_inner_m: [1.486, 0.262, 0.211]
      tie_rod_outer_m: [1.486, 0.716, 0.211]
      wheel_centre_m: [1.4, 0.775, 0.3]
      spring_chassis_m: [1.4, 0.499, 0.592]
      spring_lower_m: [1.4, 0.657, 0.161]
      rack_gain_m_per_rad: 0.0078
    spring_rate_Npm: 189800.0
    damping_Nspm: 8120.0
  rear:
    left:
      upper_front_m: [-1.203, 0.329, 0.395]
      upper_rear_m: [-1.597, 0.329, 0.408]
      upper_ball_m: [-1.387, 0.678, 0.434]
      lower_front_m: [-1.163, 0.263, 0.145]
      lower_rear_m: [-1.611, 0.263, 0.151]
      lower_ball_m: [-1.407, 0.704, 0.158]
      tie_rod_inner_m: [-1.505, 0.263, 0.197]
      tie_rod_outer_m: [-1.505, 0.697, 0.197]
      wheel_centre_m: [-1.4, 0.75, 0.3]
      spring_chassis_m: [-1.4, 0.487, 0.592]
      spring_lower_m: [-1.4, 0.632, 0.161]
    spring_rate_Npm: 221500.0
    damping_Nspm: 8770.0
  travel_m: [-0.035, 0.05]
  tyre_radial_stiffness_Npm: 220000.0
  tyre_radial_damping_Nspm: 200.0
  knuckle_mass_kg: 0.0
