# Ablation: as gradient_unbounded.yaml with the study's bounds, projected in the P_up-weighted Frobenius metric,
# which is not the metric of Gamma = 1 (the Lyapunov argument does not cover it).
design: model_errors
gains: rule
draws: 30
controllers: [slotine_li_gradient]
gradient_parameter_gain: 1.0
gradient_metric: euclidean
parameter_margin: 4.0
rotor_bounds: [0.015, 20.0]
