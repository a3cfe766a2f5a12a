# The model-error study on several arms (SI units). Every key is optional: a missing key keeps the default of
# experiments/robustness_arms.py, an unknown key is an error.
arms: [lbr4p, planar3, ur5, panda, z1, kinova, xarm7]   # shipped names and example-robot-data descriptions
periods: [0.005, 0.01]
draws: 8                              # per arm, every period equally often
seed: 0
controllers: [idfl, pd, acpp, acpp_box, acpp_natural, adaptive, slotine_li_gradient, slotine_li_natural]
duration: 600.0                       # a cap on every run's length
accuracy: 1.0e-6
workers: 2
smoke_duration: 2.0
smoke_draws: 2
