# mltp reference GT car: 1,300 kg, 400 kW, rear drive, moderate downforce (representative of the GT3
# class, not one car). Public figures of the class: FIA GT3 cars weigh 1,250-1,350 kg and make
# 370-440 kW after balance of performance; wheelbase about 2.65 m, overall width about 2.0 m; 18-inch
# slicks of about 0.34 m loaded radius; downforce Cl A ~ 1.9 m^2 and Cd A ~ 0.9 m^2 at the
# aero settings of a medium-speed circuit. Ride 2.6 Hz.
# Suspension: double-wishbone corners of the FSAE reference geometry scaled about the wheel centre by
# the wheel radius, placed at (a, +-t/2, R) and (-b, +-t/2, R) of this car (design frame: origin on the
# ground below the CoM, x forward, y left, z up); spring rates for the ride frequency below with the
# tyre in series (motion ratio 0.79), dampers 0.6 of critical in ride. Self-authored, not a real car's.
# Tyre: a self-authored Magic Formula set of the class (peak mu, its fall with load, slip stiffness
# ~18-20 Fz, cornering stiffness ~Ky Fz/rad at Fz0); NOT Tire Test Consortium or supplier data.
name: mltp GT car (representative of the class)
chassis:
  mass_kg: 1300.0
  inertia_kgm2: {xx: 450.0, yy: 1800.0, zz: 2000.0}
  cog_height_m: 0.45
  wheelbase_m: 2.65
  cog_to_front_axle_m: 1.3
  track_front_m: 1.68
  track_rear_m: 1.62
  roll_stiffness_front_share: 0.55
  half_width_m: 1.0
wheels: {radius_m: 0.34, spin_inertia_kgm2: 1.5, mass_kg: 25.0, camber_front_deg: -3.0, camber_rear_deg: -2.0}
steering: {ratio: 13.0, max_steering_wheel_deg: 360.0}
aero: {air_density_kgm3: 1.2, frontal_area_m2: 2.0, cd: 0.45, cl: 0.95, balance: 0.42}
brakes: {balance: 0.58, max_torque_Nm: 9000.0}
powertrain: {max_power_W: 400000.0, max_torque_Nm: 4500.0, drive: rear_open_differential}
tyre:
  Fz0_N: 3500.0
  longitudinal: {pCx1: 1.6, pDx1: 1.48, pDx2: -0.1, pDx3: 2.0, pEx1: 0.3, pKx1: 20.0, pKx3: -0.2}
  lateral: {pCy1: 1.45, pDy1: 1.45, pDy2: -0.1, pDy3: 3.0, pEy1: -0.2, pKy1: 30.0, pKy2: 2.0, pVy3: 0.2}
  combined: {rBx1: 12.0, rBx2: 10.0, rCx1: 1.05, rBy1: 10.0, rBy2: 8.0, rCy1: 1.05}
suspension:
  front:
    left:
      upper_front_m: [1.524, 0.333, 0.447]
      upper_rear_m: [1.076, 0.333, 0.462]
      upper_ball_m: [1.285, 0.751, 0.492]
      lower_front_m: [1.539, 0.258, 0.164]
      lower_rear_m: [1.032, 0.258, 0.171]
      lower_ball_m: [1.307, 0.788, 0.179]
      tie_rod_inner_m: [1.397, 0.258, 0.239]
      tie_rod_outer_m: [1.397, 0.773, 0.239]
      wheel_centre_m: [1.3, 0.84, 0.34]
      spring_chassis_m: [1.3, 0.527, 0.671]
      spring_lower_m: [1.3, 0.706, 0.182]
      rack_gain_m_per_rad: 0.0075
    spring_rate_Npm: 179500.0
    damping_Nspm: 11250.0
  rear:
    left:
      upper_front_m: [-1.126, 0.333, 0.447]
      upper_rear_m: [-1.574, 0.333, 0.462]
      upper_ball_m: [-1.335, 0.728, 0.492]
      lower_front_m: [-1.082, 0.258, 0.164]
      lower_rear_m: [-1.589, 0.258, 0.171]
      lower_ball_m: [-1.357, 0.758, 0.179]
      tie_rod_inner_m: [-1.469, 0.258, 0.224]
      tie_rod_outer_m: [-1.469, 0.75, 0.224]
      wheel_centre_m: [-1.35, 0.81, 0.34]
      spring_chassis_m: [-1.35, 0.512, 0.671]
      spring_lower_m: [-1.35, 0.676, 0.182]
    spring_rate_Npm: 195100.0
    damping_Nspm: 11510.0
  travel_m: [-0.04, 0.06]
  tyre_radial_stiffness_Npm: 300000.0
  tyre_radial_damping_Nspm: 200.0
  knuckle_mass_kg: 0.0
