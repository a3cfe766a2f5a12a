model: lbr4p
q_d: [0.0, 1.5707963267948966, -1.5707963267948966, -1.7453292519943295, 0.0, 0.0,
  0.0]
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
q0: [0.0, 0.5235987755982988, 0.0, -1.7453292519943295, 0.0, 0.0, 0.0]
period: 0.025
duration: 50.0
actuator_set: ott2008
true_reflected_inertia_scale: 1.0
sweep_periods: [0.05, 0.025, 0.01, 0.005]
sweep_beta: 0.001
sweep_initial_estimate: 0.05
sensitivity_scales: [0.25, 0.5, 2.0]
sensitivity_actuator_sets: [iiwa14_estimate]
accuracy: 1.0e-08
workers: 2
smoke_duration: 2.0
compiled: false
