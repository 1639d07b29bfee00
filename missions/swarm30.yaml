# Thirty Crazyflies in an 8 x 8 m Lighthouse area with eight poles: the flight benchmark's
# largest case (python -m rrtapf_flight.bench.flight; swarm20 is its first twenty UAVs) and
# the scale demo: rrtapf fly missions/swarm30.yaml --sim
# Poses at 50 Hz (control.pose_rate_hz): each UAV asks for about 70 exchanges/s of a Crazyradio's
# 500, five UAVs per radio fill it to 70 % (rrtapf plan prints the budget): six radios, 0..5.
name: swarm30
units: cm
seed: 5
flight_zone: {x: [0, 800], y: [0, 800], z: [0, 250]}
goal: [650, 650]
safe_zone: {x: [510, 790], y: [510, 790]}
uavs:
  - {id: cf1, uri: radio://0/20/2M/E7E7E7E701, start: [30, 30, 40]}
  - {id: cf2, uri: radio://0/20/2M/E7E7E7E702, start: [75, 30, 45]}
  - {id: cf3, uri: radio://0/20/2M/E7E7E7E703, start: [120, 30, 50]}
  - {id: cf4, uri: radio://0/20/2M/E7E7E7E704, start: [165, 30, 55]}
  - {id: cf5, uri: radio://0/20/2M/E7E7E7E705, start: [210, 30, 60]}
  - {id: cf6, uri: radio://1/40/2M/E7E7E7E706, start: [255, 30, 65]}
  - {id: cf7, uri: radio://1/40/2M/E7E7E7E707, start: [300, 30, 70]}
  - {id: cf8, uri: radio://1/40/2M/E7E7E7E708, start: [345, 30, 75]}
  - {id: cf9, uri: radio://1/40/2M/E7E7E7E709, start: [390, 30, 80]}
  - {id: cf10, uri: radio://1/40/2M/E7E7E7E70A, start: [435, 30, 85]}
  - {id: cf11, uri: radio://2/60/2M/E7E7E7E70B, start: [30, 75, 90]}
  - {id: cf12, uri: radio://2/60/2M/E7E7E7E70C, start: [75, 75, 95]}
  - {id: cf13, uri: radio://2/60/2M/E7E7E7E70D, start: [120, 75, 100]}
  - {id: cf14, uri: radio://2/60/2M/E7E7E7E70E, start: [165, 75, 105]}
  - {id: cf15, uri: radio://2/60/2M/E7E7E7E70F, start: [210, 75, 110]}
  - {id: cf16, uri: radio://3/80/2M/E7E7E7E710, start: [255, 75, 115]}
  - {id: cf17, uri: radio://3/80/2M/E7E7E7E711, start: [300, 75, 120]}
  - {id: cf18, uri: radio://3/80/2M/E7E7E7E712, start: [345, 75, 125]}
  - {id: cf19, uri: radio://3/80/2M/E7E7E7E713, start: [390, 75, 130]}
  - {id: cf20, uri: radio://3/80/2M/E7E7E7E714, start: [435, 75, 135]}
  - {id: cf21, uri: radio://4/100/2M/E7E7E7E715, start: [30, 120, 140]}
  - {id: cf22, uri: radio://4/100/2M/E7E7E7E716, start: [75, 120, 145]}
  - {id: cf23, uri: radio://4/100/2M/E7E7E7E717, start: [120, 120, 150]}
  - {id: cf24, uri: radio://4/100/2M/E7E7E7E718, start: [165, 120, 155]}
  - {id: cf25, uri: radio://4/100/2M/E7E7E7E719, start: [210, 120, 160]}
  - {id: cf26, uri: radio://5/120/2M/E7E7E7E71A, start: [255, 120, 165]}
  - {id: cf27, uri: radio://5/120/2M/E7E7E7E71B, start: [300, 120, 170]}
  - {id: cf28, uri: radio://5/120/2M/E7E7E7E71C, start: [345, 120, 175]}
  - {id: cf29, uri: radio://5/120/2M/E7E7E7E71D, start: [390, 120, 180]}
  - {id: cf30, uri: radio://5/120/2M/E7E7E7E71E, start: [435, 120, 185]}
obstacles:
  - {center: [200, 250], radius: 10, height: 250}
  - {center: [330, 200], radius: 10, height: 250}
  - {center: [420, 330], radius: 12, height: 250}
  - {center: [260, 420], radius: 12, height: 250}
  - {center: [520, 300], radius: 10, height: 250}
  - {center: [360, 520], radius: 10, height: 250}
  - {center: [150, 520], radius: 12, height: 250}
  - {center: [480, 450], radius: 10, height: 250}
planner: {step: 5, max_iterations: 4000, goal_bias: 0.1, clearance: 15}
smoothing: {spacing: 1}
apf: {robot_radius: 12, sensing_range: 25}
control: {time_limit: 150, pose_rate_hz: 50}
