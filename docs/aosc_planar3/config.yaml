model: planar3
frame: planar3_tip
task_rows: [0, 1]
q0: [0.7853981633974483, 0.7853981633974483, 0.7853981633974483]
kz: 2.0
knu: 4.0
gamma: 0.5
gamma_d: 0.1
gamma_n: 0.8
epsilon: 1.6
initial_beta: 0.01
initial_phi_d: [0.5, 0.5, 0.5, 0.5, 0.5]
initial_phi_n: 0.0
phi_d_min: [0.01, 0.01, 0.01, 0.01, 0.01]
denominator_tolerance: 0.001
period: 0.001
log_period: 0.001
saved_log_stride: 10
duration: 100.0
center: [0.0, 2.0]
radius: 0.1
angular_frequency: 0.25
nullspace_amplitudes: [0.1, 0.1, 0.02]
nullspace_frequency: 1.0
nullspace_phases: [0.0, 1.5707963267948966, 1.5707963267948966]
wrong_mass_scale: 1.5
wrong_inertia_scale: 0.5
accuracy: 1.0e-08
workers: 2
smoke_duration: 3.0
