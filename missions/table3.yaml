# The paper's flight experiment (Table III): three Crazyflies, three cylindrical obstacles.
# Table III gives obstacle centres only; the radius (10 cm), the safe zone and the UAV radius
# are ours: docs/method.md, section 8, gives the reasons and the conflict with the paper's Fig. 7.
name: table3
units: cm
seed: 1
flight_zone: {x: [0, 200], y: [0, 200], z: [0, 150]}
goal: [170, 170]
safe_zone: {x: [145, 195], y: [145, 195]}
uavs:
  - {id: cf1, uri: radio://0/80/2M/E7E7E7E701, start: [18, 42, 20]}
  - {id: cf2, uri: radio://0/80/2M/E7E7E7E702, start: [14, 10, 50]}
  - {id: cf3, uri: radio://0/80/2M/E7E7E7E703, start: [44, 10, 70]}
obstacles:
  - {center: [80, 80], radius: 10, height: 150}
  - {center: [100, 120], radius: 10, height: 150}
  - {center: [130, 100], radius: 10, height: 150}
planner: {step: 5, max_iterations: 1000, goal_bias: 0.1, clearance: 15}
smoothing: {spacing: 1}
# A Crazyflie 2.x is about 13 cm across its propellers; a 12 cm robot radius keeps the three
# about 26 cm apart horizontally at the goal, so that they land side by side, not stacked.
# The planner keeps 15 cm from every obstacle, more than that radius.
apf: {robot_radius: 12, sensing_range: 25}
