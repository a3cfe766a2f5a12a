# Monte Carlo robustness on the LBR4+ (SI units). Every key is optional: a missing key keeps the default of
# experiments/robustness_lbr4p.py, an unknown key is an error.
model: lbr4p                          # a shipped name, a URDF/SDFormat file or a YAML arm spec (a relative path: from this folder)
q0: [0.0, 0.5235987755982988, 0.0, -1.7453292519943295, 0.0, 0.0, 0.0]         # the ACPP paper's [0, pi/6, 0, -5pi/9, 0, 0, 0]
q_d: [0.0, 1.5707963267948966, -1.5707963267948966, -1.7453292519943295, 0.0, 0.0, 0.0]  # [0, pi/2, -pi/2, -5pi/9, 0, 0, 0]
design: both                          # actuator_inertia | model_errors | both
gains: rule                           # model_errors design: paper | rule (acpp_drake.analysis.gain_rule.rule_gains)
draws: 100                            # per design; each draw takes one period from periods, every period equally often
model_errors_draws: null              # the model-error design's own count (null: draws); its runs cost ~10x more
seed: 0
periods: [0.001, 0.005, 0.01, 0.025, 0.05]
durations: null                       # model_errors: run length per period; null: max(15 s, 12 000 T, 20 tau, 3 t_int) (tau the rule's slowest
                                      # time constant, t_int its integral action's time to remove the expected gravity error): 15, 60, 120, 300, 600 s here
duration: 600.0                       # a cap on every run's length
controllers: [idfl, pd, acpp, acpp_box, acpp_natural, adaptive, slotine_li_gradient, slotine_li_natural]
actuator_inertia_controllers: [idfl, pd, acpp, acpp_box]
actuator_inertia_duration: 20.0
inertia_scale_range: [0.25, 4.0]      # true reflected inertia x this, log-uniform per joint
link_scale_spread: 0.2                # model_errors: link masses and inertias x [0.8, 1.2], one factor each per draw
payload_mass_range: [0.0, 3.0]        # kg, on link 7 (null: derived from the effort limits, payload_torque_fraction)
payload_center_of_mass: [0.0, 0.0, 0.05]
max_position_noise: 1.0e-4            # rad; each draw takes a fraction of both maxima
max_velocity_noise: 1.0e-3            # rad/s
effort_limits: true
kp: 9.0                               # the paper's gains: actuator_inertia design, and model_errors with gains: paper
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
beta_max: 20.0                        # ACPP box: above the largest true reflected inertia the draws allow (17.8)
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
accepted_error: 0.05                  # the gain rule's x [rad]
sampling_margin: 0.25                 # the gain rule's K_v,j T / H_lo,j
coupled_margin: 1.0                   # ... and its bound on T lambda_max(K_v H^-1) over the task's postures (the limit is 2)
check_stability: true                 # ... and the sampled loop of the lightest plant checked at 1.5 T
parameter_gain: 10.0                  # the natural full-parameter law's gamma with gains: paper (1.0 left |q - q_d| ~1e-3 at 25 s on probe draws)
parameter_rate: 0.35                  # gains: rule: its gamma = parameter_rate K_v [rad / (N m s)]: 30, 6.1, 3.0, 1.2, 0.61 at the periods
natural_rate: 1.5                     # gains: rule: per body gamma_b = natural_rate / rho_b, every body's integral action at its prior at 1.5 /s (= alpha); null: one gamma
gradient_rate: null                   # gains: rule, metric upper: the gradient law's gamma_b likewise at the bound; null: gradient_parameter_gain
gradient_parameter_gain: 0.1          # the gradient full-parameter law's gamma (Gamma = gamma G(P_up)^-1 with metric upper)
gradient_metric: upper                # euclidean: Gamma = gamma 1; upper: the log-det metric at the bound (its projection exact)
max_rate: 4.0                         # its trust region, nepers per second
parameter_margin: 4.0                 # both full-parameter laws: pseudo-inertias below the largest body the model error allows x this
                                      # (1.25 pinned every link at the bound on draw 0 and left 0.19 rad at 25 s; 4 gave the unbounded run's error)
lower_fraction: 1.0e-5                # ... and above this fraction of it (link 7 starts at 3.7e-4 of it; null margin: no bound)
rotor_bounds: arm                     # both: rotor estimates per joint in [beta, 1.25 x the largest truth a draw allows]; [low, high]; null: none
compiled: true                        # IDFL, PD and the ACPP laws as Drake C++ systems (equal to round-off)
backend: auto                         # the full-parameter laws' regressor: auto (compiled where it applies) | drake | numba
accuracy: 1.0e-6
workers: 2
min_success_rate: 0.8                 # a recommended law settles at least this share of the draws, with no failed run
smoke_duration: 3.0
smoke_draws: 2
