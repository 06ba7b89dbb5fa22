# A variant of the KHR-3HV with 20 % longer shanks (0.0768 m): an example of a second
# robot that needs no code. Longer legs under the same joint angles take longer steps.
defaults:
  - kondo_khr3hv
  - _self_
name: kondo_long_shank
leg:
  - {name: sole_to_ankle_roll, segment: foot, length: 0.026, mass: 0.08333333333333333}
  - {name: ankle_roll_to_pitch, segment: foot, length: 0.04, mass: 0.08333333333333333}
  - {name: shank, segment: shank, length: 0.0768, mass: 0.08333333333333333}
  - {name: thigh, segment: thigh, length: 0.0645, mass: 0.08333333333333333}
  - {name: hip_pitch_to_roll, segment: pelvis, length: 0.0385, mass: 0.08333333333333333}
  - {name: hip_roll_to_pelvis, segment: pelvis, length: 0.028, mass: 0.08333333333333333}
