# @package _global_
# Thesis 4.5.1, "Influence of mass" (Figs. 4-12, 4-13): the sprung mass doubled.
defaults:
  - override /vehicle: sprung_mass
  - override /track: smooth
study:
  description: Sprung mass at 100 km/h with the car-body mass x1 and x2.
  design: grid
  factors:
    body_mass: {key: vehicle.body_mass, scale: [1.0, 2.0], n_levels: 2, long_name: car-body mass}
  outputs: [peak_midspan_displacement, daf, peak_midspan_acceleration, peak_body_acceleration]
  histories: [midspan_displacement, midspan_acceleration_en, body_displacement, body_acceleration, contact_force]
  history_dt: 0.004
  notes: |
    The thesis finds the midspan displacement doubled with the mass; we get 2.408 and 4.820 mm, a
    factor 2.002, with the DAF unchanged at 1.092. With a stiff suspension and a vehicle much
    lighter than the bridge this is the static proportionality; the small excess comes from the
    changed vehicle-to-bridge mass ratio and vehicle frequency. The car-body acceleration grows by
    a factor 2.3 (0.157 to 0.356 m/s²).
