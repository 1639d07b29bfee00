# The paper's high-density simulation scenario (Section III-A, Table I), in the paper's grid
# units, read as metres (units: m). Robots and obstacles are drawn per seed from random_layout;
# `rrtapf paper-sim --scenario high` runs it. Obstacle sizes and speeds are not in the paper:
# docs/method.md gives the choice and the evidence.
name: paper-high
units: m
seed: 0
flight_zone: {x: [0, 100], y: [0, 100], z: [0, 10]}
goal: [85, 85]
safe_zone: {x: [70, 100], y: [70, 100]}
uavs: []
obstacles: []
random_layout:
  robots: 6
  obstacles: 20
  start_zone: [0, 30]
  obstacle_radius: [2, 4]
  obstacle_speed: [0.0005, 0.002]
planner: {step: 1, max_iterations: 1000, goal_bias: 0.1, clearance: 1}
smoothing: {spacing: 0.1}
apf: {k_att: 0.5, eta: 0.5, influence: 25, equilibrium_threshold: 0.035, perturbation: every_step}
