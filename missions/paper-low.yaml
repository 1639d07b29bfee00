# The paper's low-density simulation scenario (Section III-A, Table I), in the paper's grid
# units, read as metres (units: m; one epoch = 1 s, so speeds are units per epoch). Robots and
# obstacles are drawn per seed from random_layout; `rrtapf paper-sim --scenario low` runs it.
# Table I fixes k_att, eta, influence, the RRT budget and step, and the force threshold; the
# rest (obstacle sizes and speeds, d, look-ahead, the rho(q, q_g) mode, the robot law, the safe
# zone factors) is not in the paper: docs/method.md gives each choice and its evidence.
name: paper-low
units: m
seed: 0
flight_zone: {x: [0, 100], y: [0, 100], z: [0, 10]}
goal: [90, 90]
safe_zone: {x: [80, 100], y: [80, 100]}
uavs: []
obstacles: []
random_layout:
  robots: 3
  obstacles: 10
  start_zone: [0, 20]
  obstacle_radius: [2, 4]
  obstacle_speed: [0.005, 0.02]
planner: {step: 1, max_iterations: 1000, goal_bias: 0.1, clearance: 1}
smoothing: {spacing: 0.1}
apf:
  length_unit: 1
  k_att: 0.5
  eta: 0.5
  influence: 25
  goal_distance: final_scaled
  goal_scale: 25
  distance_factor: 2
  lookahead: 2
  follower_window: 4
  robot_radius: 1
  min_distance: 0.1
  robot_repulsion: plain
  eta_robot: 0.5
  sensing_range: 10
  safe_attraction_factor: 0.5
  safe_robot_repulsion_factor: 3
  equilibrium_threshold: 0.03
  perturbation: every_step
