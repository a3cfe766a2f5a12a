# The unknown-payload experiment on the LBR4+ (SI units). Every key is optional: a missing key keeps the
# default of experiments/payload_lbr4p.py, an unknown key is an error.
model: lbr4p            # a shipped name, a URDF/SDFormat file or a YAML arm spec (a relative path: from this folder)
center: [0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0]   # rad; the sinusoids' centre, inside the joint limits
base_frequencies: [0.31, 0.73, 1.19]           # rad/s; joint j uses base * (1 + joint_frequency_step * j)
joint_frequency_step: 0.11
reach_fraction: 0.8     # amplitude sum per joint: this fraction of the distance to the nearer limit ...
max_reach: 1.2          # ... but at most this [rad]
payload_mass: 3.0                          # kg
payload_center_of_mass: [0.08, 0.0, 0.04]  # m, in link 7's frame: 0.08 m off the flange axis
payload_radius: 0.05                       # m: a solid sphere (its inertia and its visual)
kp: 100.0
kv: 20.0
alpha: 2.0
period: 0.005
duration: 120.0
initial_rotor_inertia: 0.5    # kg m^2, every joint (true: 1.39 ... 4.45)
rotor_gain: 0.15              # L_m
acpp_beta: 0.015
gradient_gain: 0.5            # Gamma of the gradient rule, every parameter
natural_gain: 1.0             # gamma of the natural rule, every body
high_gain_factor: 10.0        # the second set-up: both full-parameter rules with 10x their gain
max_step: 0.02                # largest natural step per sample [nepers]: e^0.02 = 2 % per sample
wide_max_step: 0.2            # the same law with a 10x wider trust region (one extra run)
backend: auto           # the full-parameter laws' regressor: auto (compiled where it applies) | drake | numba
accuracy: 1.0e-8
workers: 2
smoke_duration: 5.0
saved_log_stride: 4           # logs/*.npz and figures keep every 4th sample; results.json uses every sample
