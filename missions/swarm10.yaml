# Ten Crazyflies in a 4 x 4 m Lighthouse area with five poles: the loop benchmark's
# larger case (rrtapf bench), and a swarm demo: rrtapf fly missions/swarm10.yaml --sim
# Four Crazyradios (radio://0..3), at most three UAVs each: one radio carries about 500
# packets/s and each UAV asks for about 120 (rrtapf plan prints the radio budget).
name: swarm10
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
  - {center: [160, 200], radius: 10, height: 200}
  - {center: [220, 140], radius: 10, height: 200}
  - {center: [120, 290], radius: 12, height: 200}
  - {center: [280, 220], radius: 12, height: 200}
  - {center: [200, 260], radius: 10, height: 200}
planner: {step: 5, max_iterations: 2000, goal_bias: 0.1, clearance: 15}
smoothing: {spacing: 1}
apf: {robot_radius: 12, sensing_range: 25}
control: {time_limit: 90}
