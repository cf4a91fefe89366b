# A loaded two-axle freight wagon (an example plug-in's preset): 22 t body on two wheelsets 9 m apart.
defaults:
  - /base/contact@_here_
  - _self_

type: two_axle_wagon
body_mass: 22000.0        # [kg]
body_inertia: 2.0e5       # pitch inertia [kg m^2]
wheelset_mass: 1200.0     # [kg]
stiffness: 1.2e6          # primary suspension of one axle [N/m]
damping: 2.0e4            # [N s/m]
wheelbase: 9.0            # [m]
