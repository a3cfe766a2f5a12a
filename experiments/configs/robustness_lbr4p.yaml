# Monte Carlo robustness on the LBR4+ (SI units). Every key is optional: a missing key keeps the default of
# experiments/robustness_lbr4p.py, an unknown key is an error.
draws: 100
seed: 0
duration: 25.0
periods: [0.001, 0.005, 0.01, 0.025, 0.05]
inertia_scale_range: [0.25, 4.0]      # true reflected inertia x this, log-uniform per joint
link_scale_spread: 0.2                # link masses and inertias x [0.8, 1.2], one factor each per draw
payload_mass_range: [0.0, 3.0]        # kg, on link 7
payload_center_of_mass: [0.0, 0.0, 0.05]
max_position_noise: 1.0e-4            # rad; each draw takes a fraction of both maxima
max_velocity_noise: 1.0e-3            # rad/s
effort_limits: true
controllers: [idfl, pd, acpp, acpp_box, acpp_natural, adaptive, slotine_li_gradient, slotine_li_natural]
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
beta_max: 5.0
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
parameter_gain: 1.0                   # the natural full-parameter law's gamma
max_step: 0.02                        # its trust region per sample, as in the payload experiment (max_rate: 4 per
                                      # second was tried: fewer failures at 1 ms, many more at 10-50 ms)
compiled: true                        # IDFL, PD and the ACPP laws as Drake C++ systems (equal to round-off)
accuracy: 1.0e-6                       # integration; 1.0e-8 gives the same success and settling time in every run (README)
workers: 2
smoke_duration: 3.0
smoke_draws: 2
