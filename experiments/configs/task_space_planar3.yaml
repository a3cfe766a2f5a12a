# The AOSC paper's circle on the planar 3-link arm (SI units). Every key is optional: a missing key keeps
# the default of experiments/task_space_planar3.py, an unknown key is an error.
model: planar3          # a shipped name, a URDF/SDFormat file or a YAML arm spec (a relative path: from this folder)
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
natural_gain: 1.0e+7      # gamma per body; the natural rule's rate is gamma P S P, P ~ 0.1-1 here
gradient_gain: 1.0e+6     # Gamma per parameter (best of 1e3..1e7 at 30 s; 1e7 is worse)
max_step: 0.2
adaptation_start: 3.0     # estimates held through the start-up transient (s ~ Lambda x 5 cm)
rotor_gain: 0.15
rotor_beta: 0.01
nullspace_gain: 0.5
joint_limits_lower: [0.0, 0.0, 0.0]          # the centring's range: about the start posture (pi/4, pi/4, pi/4)
joint_limits_upper: [1.5707963267948966, 1.5707963267948966, 1.5707963267948966]
khatib_kz: 10.0
khatib_knu: 10.0
tee_yan_kz: 20.0           # Tee & Yan's law with its peak torque matched to slotine_li_natural's (11 N m);
tee_yan_knu: 70.0          # the paper's gains (2, 4, eps 1.6) command 0.07 N m and end 9e-3 m off
tee_yan_epsilon: 14.0
effort_limits: true
log_period: 0.001
saved_log_stride: 10
backend: auto           # the full-parameter laws' regressor: auto (compiled where it applies) | drake | numba
accuracy: 1.0e-8
workers: 2
smoke_duration: 6.0      # --smoke: 3 s frozen, 3 s adapting
