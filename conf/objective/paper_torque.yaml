# The paper's objective (conf/objective/paper.yaml) plus a servo torque limit
# (gaitlab/torque.py): score += torque_weight * sum over hip, knee, ankle of
# max(peak |tau| - torque_limit, 0) + energy_weight * energy per step, and a gait is feasible
# only within the limit. Example: gaitlab objective=paper_torque objective.torque_limit=0.3
defaults:
  - paper
  - _self_

_target_: gaitlab.torque.TorqueLimitedObjective
torque_limit: null     # N m; null: the robot's servo_torque_limit
torque_weight: 10000.0  # score per N m above the limit
energy_weight: 0.0     # score per J of energy per step (0: not in the score)
