# Table III's room, drones and poles with a goal 0.7-1.0 m from the starts instead of 2 m: the
# flights of the tests that check a runner's reaction, not the route, navigate for about 4 s
# instead of 9 (the suite's wall time is its real-time flights). missions/table3.yaml itself
# is flown by the tests of the README's command and the replay, and by the full rehearsal.
name: table3-short
units: cm
seed: 1
flight_zone: {x: [0, 200], y: [0, 200], z: [0, 150]}
goal: [110, 40]
safe_zone: {x: [85, 135], y: [15, 65]}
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
apf: {robot_radius: 12, sensing_range: 25}
# Shorter take-off and landing than the defaults (2 s, 2.5 s): 0.7 m/s up and 0.47 m/s down
# at most, within what a Crazyflie flies.
control: {takeoff_duration: 1, landing_duration: 1.5}
