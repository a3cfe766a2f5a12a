# The LBR4+ tracking a 3-D circle with the position of link 7's origin (m = 3, n = 7: four degrees of
# redundancy), under gravity (SI units). Every key is optional: a missing key keeps the default of
# experiments/task_space_planar3.py, an unknown key is an error.
model: lbr4p            # a shipped name, a URDF/SDFormat file or a YAML arm spec (a relative path: from this folder)
circle_center: [-0.6, 0.0, 0.5]
circle_radius: 0.1
circle_angular_frequency: 0.4
circle_axes: [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]   # a vertical circle in the y-z plane
duration: 100.0
period: 0.001
q_seed: [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0]
start_offset: 0.05
wrong_mass_scale: 0.5
wrong_inertia_scale: 0.5
task_gain: 10.0
kd: 50.0
natural_gain: 10.0          # gamma per body (the LBR4+ links weigh 2-4 kg: the natural rate grows with P^2; 1e4 collapses a pseudo-inertia)
gradient_gain: 100.0        # Gamma per parameter (1e3 diverges)
max_step: 0.2
adaptation_start: 3.0
rotor_gain: 0.15
rotor_beta: 0.01
nullspace_gain: 0.5
joint_limits_lower: null     # the model file's limits: the centring pulls towards their middles
joint_limits_upper: null
khatib_kz: 10.0
khatib_knu: 10.0
effort_limits: true
log_period: 0.001
saved_log_stride: 10
accuracy: 1.0e-8
workers: 2
smoke_duration: 6.0
