model: lbr4p
q_d: [0.0, 1.5707963267948966, -1.5707963267948966, -1.7453292519943295, 0.0, 0.0,
  0.0]
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
design: both
gains: rule
draws: 100
seed: 0
duration: 600.0
periods: [0.001, 0.005, 0.01, 0.025, 0.05]
durations: [15.0, 60.0, 120.0, 300.0, 600.0]
controllers: [idfl, pd, acpp, acpp_box, acpp_natural, adaptive, slotine_li_gradient,
  slotine_li_natural]
actuator_inertia_controllers: [idfl, pd, acpp, acpp_box]
actuator_inertia_duration: 20.0
inertia_scale_range: [0.25, 4.0]
link_scale_spread: 0.2
payload_mass_range: [0.0, 3.0]
payload_torque_fraction: 0.2
payload_center_of_mass: [0.0, 0.0, 0.05]
max_position_noise: 0.0001
max_velocity_noise: 0.001
effort_limits: true
q0: [0.0, 0.5235987755982988, 0.0, -1.7453292519943295, 0.0, 0.0, 0.0]
beta_max: 20.0
accepted_error: 0.05
sampling_margin: 0.25
coupled_margin: 1.0
parameter_gain: 10.0
parameter_rate: 0.35
natural_rate: 1.5
gradient_parameter_gain: 0.1
gradient_metric: upper
max_rate: 4.0
max_step: 0.02
parameter_margin: 4.0
lower_fraction: 1.0e-05
rotor_bounds: arm
rotor_bound_margin: 1.25
check_stability: true
min_success_rate: 0.8
compiled: true
backend: auto
accuracy: 1.0e-06
workers: 2
smoke_duration: 3.0
smoke_draws: 2
