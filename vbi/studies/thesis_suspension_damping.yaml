# @package _global_
# Thesis 4.5.2, "Influence of vehicle's suspension damping" (Figs. 4-23, 4-24).
defaults:
  - override /vehicle: rail_car_10dof
  - override /track: smooth
speed_kmh: 200.0
study:
  description: 10-DOF rail car at 200 km/h with the primary and secondary suspension damping x1 and x2.
  design: grid
  factors:
    primary_damping: {key: vehicle.primary_damping, levels: [7.5e3, 15.0e3], long_name: primary damping per wheelset}
    secondary_damping: {key: vehicle.secondary_damping, levels: [16.35e3, 32.7e3], long_name: secondary damping per bogie}
  outputs: [peak_midspan_displacement, daf, peak_midspan_acceleration, peak_body_acceleration]
  histories: [body_acceleration, vehicle_displacement, vehicle_acceleration]
  history_dt: 0.004
  notes: |
    The thesis finds the car body governed by the secondary suspension and the bogies affected by
    both; the values it doubled are not listed, so we double each of the Table 4-2 values. On a
    smooth deck at 200 km/h the car body's bounce range falls from 5.31 to 5.11 mm with the
    secondary damping doubled and to 5.28 mm with the primary doubled, while the leading bogie's
    falls from 11.31 mm to 10.90 (secondary), 10.70 (primary) and 10.24 mm (both): the thesis's
    reading. The car-body peak acceleration is another matter: it grows from 0.095 to 0.127 m/s²
    with the secondary damping doubled (a stiffer damper passes more of the bogie's motion) and
    falls to 0.090 m/s² with the primary doubled. The deck hardly notices (peak 9.71-9.78 mm).
