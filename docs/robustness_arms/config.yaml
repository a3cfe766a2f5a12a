arms: [lbr4p, planar3, ur5, panda, z1, kinova, xarm7]
periods: [0.005, 0.01]
draws: 8
seed: 0
controllers: [idfl, pd, acpp, acpp_box, acpp_natural, adaptive, slotine_li_gradient,
  slotine_li_natural]
duration: 600.0
accuracy: 1.0e-06
workers: 2
smoke_duration: 2.0
smoke_draws: 2
