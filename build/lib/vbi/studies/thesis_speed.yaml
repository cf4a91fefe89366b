# @package _global_
# Thesis 4.5.1, "Influence of speed" (Figs. 4-10, 4-11): the sprung mass at 100, 200, 300 km/h.
defaults:
  - override /vehicle: sprung_mass
  - override /track: smooth
study:
  description: Sprung mass (Table 4-1) crossing the 25 m thesis bridge at 100, 200 and 300 km/h.
  design: grid
  factors:
    speed_kmh: {key: speed_kmh, levels: [100.0, 200.0, 300.0], long_name: vehicle speed}
  outputs: [peak_midspan_displacement, daf, peak_midspan_acceleration, peak_body_acceleration]
  histories: [midspan_displacement, midspan_acceleration_en, body_displacement, body_acceleration, contact_force]
  history_dt: 0.004
  notes: |
    The thesis reports that doubling and tripling the speed raises the peak midspan displacement
    by factors 1.1 and 1.4, the car-body displacement by 1.69 and 2, and the car-body acceleration
    by 4.6 and 8.3. We get 1.055 and 1.331 for the displacement (2.408, 2.541, 3.206 mm) and 4.9
    and 8.5 for the car-body acceleration (0.157, 0.772, 1.329 m/s²): the same trend, within
    about 5 %.

    Our bridge response follows the closed-form moving-force series (DAF within 0.3 %, see the
    README); the thesis's own midspan value at 100 km/h (2.05 mm with Lagrange, 2.07 mm with EMBS,
    read when the load is at midspan) is below the 2.206 mm static deflection, which a converged
    solution cannot give (see docs/thesis-departures.md). Car-body displacements here include the static sag of the
    suspension (positive downward), so their ratios differ from ratios of dynamic parts.
