# The AOSC paper's section IV set-up (SI units). Every key is optional: a missing key keeps the default
# of experiments/aosc_planar3.py, an unknown key is an error.
model: planar3          # a shipped name, a URDF/SDFormat file or a YAML arm spec (a relative path: from this folder)
frame: planar3_tip      # the task point: this frame's origin
task_rows: [0, 1]       # x, y of the world (Tee & Yan: n = m + 1)
q0: [0.7853981633974483, 0.7853981633974483, 0.7853981633974483]   # (pi/4, pi/4, pi/4)
kz: 2.0
knu: 4.0
gamma: 0.5
gamma_d: 0.1
gamma_n: 0.8
epsilon: 1.6
initial_beta: 0.01
initial_phi_d: [0.5, 0.5, 0.5, 0.5, 0.5]   # every entry of phi_d_hat(0)
initial_phi_n: 0.0
phi_d_min: [0.01, 0.01, 0.01, 0.01, 0.01]   # lower bound of the phi_d box (ERRATA B3); not in the paper
denominator_tolerance: 1.0e-3   # a sample with d_hat below it stops the run (near a singularity)
period: 0.001
log_period: 0.001      # every number in results.json uses every control sample
saved_log_stride: 10   # figures and logs/*.npz keep every 10th sample
duration: 100.0
center: [0.0, 2.0]
radius: 0.1
angular_frequency: 0.25
nullspace_amplitudes: [0.1, 0.1, 0.02]
nullspace_frequency: 1.0
nullspace_phases: [0.0, 1.5707963267948966, 1.5707963267948966]   # tau_n = (0.1 sin t, 0.1 cos t, 0.02 cos t)
wrong_mass_scale: 1.5
wrong_inertia_scale: 0.5
accuracy: 1.0e-8
workers: 2
smoke_duration: 3.0
