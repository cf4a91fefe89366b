# Constant force(s) at constant speed; default = weight of the Table 4-1 vehicle (5750 kg x 9.81)
type: moving_force
force: 56407.5            # [N], scalar or one per axle
axle_offsets: [0.0]       # distance of each axle behind the first [m]
