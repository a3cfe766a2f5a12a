model: lbr4p
q_d: [0.0, 1.5707963267948966, -1.5707963267948966, -1.7453292519943295, 0.0, 0.0,
  0.0]
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
periods: [0.005, 0.025, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8]
search_lower: 0.1
search_upper: 0.8
search_tolerance: 0.005
check_margin: 0.05
check_offset: 0.01
duration: 120.0
accuracy: 1.0e-08
workers: 2
smoke_duration: 10.0
