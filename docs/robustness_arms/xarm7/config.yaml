model: /work/main/docs/robustness_arms/specs/xarm7.yaml
q_d: [1.2566370614359172, 0.4330399999999998, 1.2566370614359172, 2.279408, 1.2566370614359172,
  1.2077675921538757, 1.2566370614359172]
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.06035282660811559, 0.14521045609385025, 0.06548542521390745,
  0.06087380088388611, 0.015469689744609234, 0.01617722568136331, 0.015013979159299999]
design: model_errors
gains: rule
draws: 8
seed: 0
duration: 600.0
periods: [0.005, 0.01]
durations: [212.0, 275.0]
controllers: [idfl, pd, acpp, acpp_box, acpp_natural, adaptive, slotine_li_gradient,
  slotine_li_natural]
actuator_inertia_controllers: [idfl, pd, acpp, acpp_box]
actuator_inertia_duration: 20.0
inertia_scale_range: [0.25, 4.0]
link_scale_spread: 0.2
payload_mass_range: [0.0, 1.06]
payload_torque_fraction: 0.2
payload_center_of_mass: [0.0, 0.0, 0.05]
max_position_noise: 0.0001
max_velocity_noise: 0.001
effort_limits: true
q0: [0.7566370614359172, -0.06696000000000019, 0.7566370614359172, 1.779408, 0.7566370614359172,
  0.7077675921538757, 0.7566370614359172]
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
