model: /work/main/docs/robustness_arms/specs/kinova.yaml
q_d: [1.256637061436, 3.6058502346188, 3.7035886727316, 1.256637061436, 3.6651914291872,
  1.256637061436]
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.015878827248687506, 0.16634870383951977, 0.04846517506141848,
  0.015098639112111572, 0.018094758854431434, 0.015077764436417231]
design: model_errors
gains: rule
draws: 8
seed: 0
duration: 600.0
periods: [0.005, 0.01]
durations: [600.0, 600.0]
controllers: [idfl, pd, acpp, acpp_box, acpp_natural, adaptive, slotine_li_gradient,
  slotine_li_natural]
actuator_inertia_controllers: [idfl, pd, acpp, acpp_box]
actuator_inertia_duration: 20.0
inertia_scale_range: [0.25, 4.0]
link_scale_spread: 0.2
payload_mass_range: [0.0, 0.82]
payload_torque_fraction: 0.2
payload_center_of_mass: [0.0, 0.0, 0.05]
max_position_noise: 0.0001
max_velocity_noise: 0.001
effort_limits: true
q0: [0.7566370614360001, 3.1058502346188, 3.2035886727316, 0.7566370614360001, 3.1651914291872,
  0.7566370614360001]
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
smoke_duration: 2.0
smoke_draws: 2
