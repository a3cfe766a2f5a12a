model: lbr4p
center: [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0]
base_frequencies: [0.31, 0.73, 1.19]
joint_frequency_step: 0.11
reach_fraction: 0.8
max_reach: 1.2
payload_mass: 3.0
payload_center_of_mass: [0.08, 0.0, 0.04]
payload_radius: 0.05
kp: 100.0
kv: 20.0
alpha: 2.0
period: 0.005
duration: 120.0
initial_rotor_inertia: 0.5
rotor_gain: 0.15
acpp_beta: 0.015
gradient_gain: 0.5
natural_gain: 1.0
high_gain_factor: 10.0
max_step: 0.02
wide_max_step: 0.2
backend: auto
accuracy: 1.0e-08
workers: 2
smoke_duration: 5.0
saved_log_stride: 4
