# mltp reference FSAE-class car (self-authored; figures are typical of the class, not one team's car).
# Sources of the figures:
#  - mass, wheelbase, tracks, CoG height, inertias: typical FSAE values as reported in the public
#    literature (e.g. Milliken & Milliken RCVD, FSAE design reports) and the paper's Table-free text;
#    inertias estimated from a 280 kg box of 2.6 x 1.4 x 0.6 m with the driver near the CoM.
#  - power limit: FSAE/Formula Student rules cap electric cars at 80 kW.
#  - aero: a typical FSAE wing package, Cl*A ~ 3.3 m^2 and Cd*A ~ 1.3 m^2 (order of magnitude of
#    published FSAE aero packages).
#  - tyre: a self-authored Magic Formula set for a 10-inch FSAE slick (peak mu ~1.6 at 700 N falling
#    with load, slip stiffness ~ 18 Fz, cornering stiffness ~ 25 Fz/rad near the nominal load).
#    NOT Tire Test Consortium data.
name: mltp FSAE reference car
chassis:
  mass_kg: 280.0              # car + 70 kg driver
  inertia_kgm2: {xx: 40.0, yy: 160.0, zz: 180.0}
  cog_height_m: 0.28
  wheelbase_m: 1.55
  cog_to_front_axle_m: 0.837  # 46 % of the weight on the front axle
  track_front_m: 1.22
  track_rear_m: 1.18
  roll_stiffness_front_share: 0.52
  half_width_m: 0.70
wheels:
  radius_m: 0.228
  spin_inertia_kgm2: 0.30
  mass_kg: 8.0
  camber_front_deg: -1.5
  camber_rear_deg: -1.0
steering:
  ratio: 5.0
  max_steering_wheel_deg: 120.0
aero:
  air_density_kgm3: 1.2
  frontal_area_m2: 1.1
  cd: 1.2
  cl: 3.0
  balance: 0.45
brakes:
  balance: 0.60
  max_torque_Nm: 2400.0
powertrain:
  max_power_W: 80000.0
  max_torque_Nm: 1100.0
  drive: rear_open_differential
tyre:
  Fz0_N: 700.0
  longitudinal: {pCx1: 1.60, pDx1: 1.65, pDx2: -0.10, pDx3: 2.0, pEx1: 0.30, pKx1: 18.0, pKx3: -0.20}
  lateral: {pCy1: 1.45, pDy1: 1.60, pDy2: -0.12, pDy3: 3.0, pEy1: -0.20, pKy1: 67.0, pKy2: 5.0, pVy3: 0.25}
  combined: {rBx1: 12.0, rBx2: 10.0, rCx1: 1.05, rBy1: 10.0, rBy2: 8.0, rCy1: 1.05}
# Double-wishbone corners of the multibody (aba) model, self-authored schematic geometry consistent
# with the figures above (wheel centres at (a, +-t/2, R) and (-b, +-t/2, R)); design frame: origin on
# the ground below the CoM, x forward, y left, z up. Spring on the lower wishbone, motion ratio ~0.79.
# Rates for ride frequencies ~3.5 Hz with the 100 kN/m tyres (front 56 kg, rear 68 kg sprung per
# corner: wheel rate = k MR^2 in series with the tyre), dampers ~0.6 of critical in ride.
suspension:
  front:
    left:
      upper_front_m: [0.987, 0.27, 0.30]
      upper_rear_m: [0.687, 0.27, 0.31]
      upper_ball_m: [0.827, 0.55, 0.33]
      lower_front_m: [0.997, 0.22, 0.11]
      lower_rear_m: [0.657, 0.22, 0.115]
      lower_ball_m: [0.842, 0.575, 0.12]
      tie_rod_inner_m: [0.902, 0.22, 0.16]
      tie_rod_outer_m: [0.902, 0.565, 0.16]
      wheel_centre_m: [0.837, 0.61, 0.228]
      spring_chassis_m: [0.837, 0.40, 0.45]
      spring_lower_m: [0.837, 0.52, 0.122]
      rack_gain_m_per_rad: 0.013   # 65 mm steering arm / steering ratio 5
    spring_rate_Npm: 60000.0
    damping_Nspm: 2300.0
  rear:
    left:
      upper_front_m: [-0.563, 0.27, 0.30]
      upper_rear_m: [-0.863, 0.27, 0.31]
      upper_ball_m: [-0.703, 0.535, 0.33]
      lower_front_m: [-0.533, 0.22, 0.11]
      lower_rear_m: [-0.873, 0.22, 0.115]
      lower_ball_m: [-0.718, 0.555, 0.12]
      tie_rod_inner_m: [-0.793, 0.22, 0.15]
      tie_rod_outer_m: [-0.793, 0.55, 0.15]
      wheel_centre_m: [-0.713, 0.59, 0.228]
      spring_chassis_m: [-0.713, 0.39, 0.45]
      spring_lower_m: [-0.713, 0.50, 0.122]
    spring_rate_Npm: 77000.0
    damping_Nspm: 2800.0
  travel_m: [-0.05, 0.08]   # bump +80 mm: the springs alone (no anti-roll bar, no bump stop) take the 2.4 g corners
  tyre_radial_stiffness_Npm: 100000.0
  tyre_radial_damping_Nspm: 100.0
  knuckle_mass_kg: 0.0
