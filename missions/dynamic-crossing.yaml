# Table III with a tracked obstacle that crosses the UAVs' paths: a person carrying a
# Crazyflie (Lighthouse deck, motors off) walks back and forth across the room at 0.3 m/s, half the UAVs' top speed.
# The flight stack sees it only through that Crazyflie's poses; in `fly --sim` a simulated
# Crazyflie carries the obstacle along `motion`, from the moment the navigation starts.
name: dynamic-crossing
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
  - id: walker
    center: [60, 60]
    radius: 12
    tracked: {uri: radio://0/80/2M/E7E7E7E7F1}
    motion: {waypoints: [[185, 60]], speed: 30, repeat: reverse}
planner: {step: 5, max_iterations: 1000, goal_bias: 0.1, clearance: 15}
smoothing: {spacing: 1}
apf: {robot_radius: 12, sensing_range: 25}
control: {max_speed: 60}
