# Newmark-beta settings every solver uses (thesis Appendix B); solver presets start from this.
beta: 0.25               # Newmark beta
gamma: 0.5               # Newmark gamma
dt: auto                 # time step [s]; auto = 1 / (40 f_max) from the model (see README)
free_vibration_s: auto   # time after the last axle leaves [s]; auto = 2 / f1
