# Issue 9's loop target at ten UAVs: dynamic-swarm's room, poles and four moving obstacles with
# swarm10's ten Crazyflies (fourteen links: ten UAVs on radio://0..3 as in swarm10, the four
# trackers on radio://4 and radio://5). python -m rrtapf_flight.bench.dynamic --mission
# missions/dynamic-swarm10.yaml flies it over seeds; the loop period error is its last column.
name: dynamic-swarm10
units: cm
seed: 3
flight_zone: {x: [0, 400], y: [0, 400], z: [0, 200]}
goal: [330, 330]
safe_zone: {x: [260, 390], y: [260, 390]}
uavs:
  - {id: cf1, uri: radio://0/80/2M/E7E7E7E701, start: [30, 30, 40]}
  - {id: cf2, uri: radio://0/80/2M/E7E7E7E702, start: [75, 30, 50]}
  - {id: cf3, uri: radio://0/80/2M/E7E7E7E703, start: [120, 30, 60]}
  - {id: cf4, uri: radio://1/90/2M/E7E7E7E704, start: [165, 30, 70]}
  - {id: cf5, uri: radio://1/90/2M/E7E7E7E705, start: [210, 30, 80]}
  - {id: cf6, uri: radio://1/90/2M/E7E7E7E706, start: [30, 75, 90]}
  - {id: cf7, uri: radio://2/100/2M/E7E7E7E707, start: [75, 75, 100]}
  - {id: cf8, uri: radio://2/100/2M/E7E7E7E708, start: [120, 75, 110]}
  - {id: cf9, uri: radio://3/110/2M/E7E7E7E709, start: [165, 75, 120]}
  - {id: cf10, uri: radio://3/110/2M/E7E7E7E70A, start: [210, 75, 130]}
obstacles:
  - {center: [160, 220], radius: 10, height: 200}
  - {center: [300, 180], radius: 12, height: 200}
  - id: walker-across                    # back and forth across the room
    center: [60, 150]
    radius: 15
    tracked: {uri: radio://4/120/2M/E7E7E7E7F1}
    motion: {waypoints: [[340, 150]], speed: 30, repeat: reverse}
  - id: walker-up                        # back and forth towards the safe zone and back
    center: [240, 60]
    radius: 15
    tracked: {uri: radio://4/120/2M/E7E7E7E7F2}
    motion: {waypoints: [[240, 235]], speed: 25, repeat: reverse}
  - id: cart                             # bounces in a box in the middle of the room
    center: [150, 210]
    radius: 15
    tracked: {uri: radio://5/125/2M/E7E7E7E7F3}
    motion: {velocity: [20, 12], bounds: {x: [60, 250], y: [170, 255]}}
  - id: round                            # round a loop on the right
    center: [330, 80]
    radius: 15
    tracked: {uri: radio://5/125/2M/E7E7E7E7F4}
    motion: {waypoints: [[385, 80], [385, 230], [330, 230]], speed: 20, repeat: loop}
planner: {step: 5, max_iterations: 3000, goal_bias: 0.1, clearance: 15}
smoothing: {spacing: 1}
apf: {robot_radius: 12, sensing_range: 25}
control: {max_speed: 60, time_limit: 90}
