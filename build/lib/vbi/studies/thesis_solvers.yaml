# @package _global_
# Thesis 4.5.1, Figs. 4-6 to 4-8: the solution methods compared on the sprung-mass case.
defaults:
  - override /vehicle: sprung_mass
  - override /track: smooth
study:
  description: Sprung mass at 100 km/h solved with every method (coupled, lagrange, embs, moving_load).
  design: grid
  factors:
    solver: {key: solver, levels: [coupled, lagrange, embs, moving_load], long_name: interaction solver}
  outputs: [peak_midspan_displacement, daf, peak_midspan_acceleration, peak_body_acceleration, max_contact_gap]
  histories: [midspan_displacement, midspan_acceleration_en, body_displacement, body_acceleration, contact_force]
  history_dt: 0.004
  notes: |
    The thesis shows its Lagrange vehicle response drifting away from EMBS (Figs. 4-6 to 4-8) and
    concludes EMBS is more accurate. Here the Lagrange solution enforces the contact on
    displacements (gap about 1e-17 m) and agrees with the fully coupled reference to 0.02 %,
    while EMBS, an approximation of the interaction, is 0.4 % low in peak displacement for this
    case; the moving load ignores the vehicle's inertia. The drift in the thesis is that of a
    velocity-level constraint (see docs/thesis-departures.md), not of the method.
