# @package _global_
# Thesis 4.5.2, "Influence of structural damping" (Figs. 4-19, 4-22): the rail car on an
# undamped and a damped bridge.
defaults:
  - override /vehicle: rail_car_10dof
  - override /track: smooth
speed_kmh: 200.0
study:
  description: 10-DOF rail car (Table 4-2) at 200 km/h, bridge Rayleigh damping ratio 0, 2 and 5 %.
  design: grid
  factors:
    bridge_damping_ratio: {key: bridge.damping_ratio, levels: [0.0, 0.02, 0.05], long_name: bridge Rayleigh damping ratio}
  outputs: [peak_midspan_displacement, daf, peak_midspan_acceleration, peak_body_acceleration]
  histories: [midspan_displacement, midspan_acceleration_en, body_acceleration, vehicle_displacement, contact_force]
  history_dt: 0.004
  notes: |
    The thesis does not state the damping ratio or the speed of this case; we use 2 and 5 % on
    modes 1 and 2 (its Eq. 2.9) at 200 km/h. As in the thesis, damping mainly acts on the free
    vibration after the car leaves and on the deck acceleration (peak 1.84, 1.49, 1.27 m/s²);
    the peak displacement changes by 2 % (9.75, 9.66, 9.55 mm; DAF 1.126, 1.116, 1.103: at this
    speed, far from resonance, the response is mostly quasi-static and damping acts on its small
    dynamic part). Our 10-DOF matrices are derived from the springs and dampers (the printed
    ones have sign errors, see docs/thesis-departures.md).
