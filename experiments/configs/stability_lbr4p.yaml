# Sampled-loop stability on the LBR4+ (SI units). Every key is optional: a missing key keeps the default of
# experiments/stability_lbr4p.py, an unknown key is an error.
model: lbr4p            # a shipped name, a URDF/SDFormat file or a YAML arm spec (a relative path: from this folder)
q_d: [0.0, 1.5707963267948966, -1.5707963267948966, -1.7453292519943295, 0.0, 0.0, 0.0]
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
periods: [0.005, 0.025, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8]   # the spectral-radius curve
search_lower: 0.1       # bisection bracket of the largest stable period [s]
search_upper: 0.8
search_tolerance: 0.005 # relative
check_margin: 0.05      # simulate at (1 -+ margin) x the predicted limit
check_offset: 0.01      # ... from q_d + this [rad]
duration: 120.0
accuracy: 1.0e-8
workers: 2
smoke_duration: 10.0
