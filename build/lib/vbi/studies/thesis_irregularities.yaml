# @package _global_
# Thesis 4.5.1, "Influence of irregularities" (Figs. 4-16, 4-17): smooth and FRA classes 4, 5, 6.
defaults:
  - override /vehicle: sprung_mass
study:
  description: Sprung mass at 100 km/h on a smooth deck and on FRA class 4, 5 and 6 profiles (seed 1).
  design: grid
  factors:
    track: {key: track, levels: [smooth, class4, class5, class6], long_name: track irregularity preset}
  outputs: [peak_midspan_displacement, daf, peak_midspan_acceleration, peak_body_acceleration, min_contact_force]
  histories: [midspan_displacement, midspan_acceleration_en, body_displacement, body_acceleration, contact_force]
  history_dt: 0.004
  notes: |
    As in the thesis, the irregularities leave the bridge displacement almost unchanged and raise
    the car-body response. The thesis quotes amplitudes of O(1e-3 mm); the Appendix A PSD with
    the Table A-1 coefficients gives millimetre amplitudes (see docs/thesis-departures.md), which is what we generate:
    each harmonic carries the exact PSD integral of its frequency cell, so the profile variance is
    the band integral. One fixed seeded profile per class makes the study deterministic.
