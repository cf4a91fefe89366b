# @package _global_
# Thesis 4.5.1, "Influence of vehicle's suspension stiffness" (Figs. 4-14, 4-15).
defaults:
  - override /vehicle: sprung_mass
  - override /track: smooth
study:
  description: Sprung mass at 100 km/h with the suspension stiffness x0.5, x1 and x2 (1.595 MN/m nominal).
  design: grid
  factors:
    stiffness: {key: vehicle.stiffness, levels: [797.5e3, 1.595e6, 3.19e6], long_name: suspension stiffness}
  outputs: [peak_midspan_displacement, daf, peak_midspan_acceleration, peak_body_acceleration]
  histories: [midspan_displacement, midspan_acceleration_en, body_displacement, body_acceleration, contact_force]
  history_dt: 0.004
  notes: |
    The thesis does not list the stiffness values it compared; we use half, nominal and double.
    As in the thesis, the bridge response hardly changes (2.405, 2.408, 2.397 mm) while the
    car-body acceleration does (0.182, 0.157, 0.309 m/s²): it is not monotonic in the stiffness,
    because the vehicle frequency moves relative to the bridge frequency and the crossing time.
