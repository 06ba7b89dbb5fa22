# Gaits that walk (gaitlab/walkable.py): the paper's objective (conf/objective/paper.yaml)
# with every constraint on the swing sole and the knee judged between the samples too (so
# feasibility does not depend on dt), plus a clearance the servos can keep: the swing sole
# at least `clearance` above the floor over the swing but its first and last
# `clearance_time`. Example: gaitlab objective=walkable optimizer=cma
defaults:
  - paper
  - _self_

_target_: gaitlab.walkable.WalkableObjective
continuous_time: true
clearance: 0.0015       # m above the floor
clearance_time: 0.03    # s after lift-off and before landing when the sole may be lower
# score per unit of sole_penetration (m), knee_overextension (rad), clearance_deficit (m)
continuous_weights: [25000.0, 2200.0, 25000.0]
