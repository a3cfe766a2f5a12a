model: planar3
circle_center: [0.0, 2.0]
circle_radius: 0.1
circle_angular_frequency: 0.25
duration: 100.0
period: 0.001
q_seed: [0.7853981633974483, 0.7853981633974483, 0.7853981633974483]
start_offset: 0.05
wrong_mass_scale: 0.5
wrong_inertia_scale: 0.5
task_gain: 10.0
kd: 50.0
natural_gain: 10000000.0
gradient_gain: 1000000.0
max_step: 0.2
adaptation_start: 3.0
rotor_gain: 0.15
rotor_beta: 0.01
nullspace_gain: 0.5
joint_limits_lower: [0.0, 0.0, 0.0]
joint_limits_upper: [1.5707963267948966, 1.5707963267948966, 1.5707963267948966]
khatib_kz: 10.0
khatib_knu: 10.0
tee_yan_kz: 20.0
tee_yan_knu: 70.0
tee_yan_gamma: 0.5
tee_yan_gamma_d: 0.1
tee_yan_gamma_n: 0.8
tee_yan_epsilon: 14.0
tee_yan_initial_beta: 0.01
tee_yan_initial_phi_d: 0.5
tee_yan_phi_d_min: 0.01
effort_limits: true
log_period: 0.001
saved_log_stride: 10
accuracy: 1.0e-08
workers: 2
smoke_duration: 6.0
