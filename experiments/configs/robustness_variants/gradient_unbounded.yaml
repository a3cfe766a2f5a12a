# Ablation on the robustness study's first draws: the gradient full-parameter law at the rule's gains, unchanged
# (Gamma = 1, no bounds); the default study bounds it and takes Gamma = 0.1 G(P_up)^-1 on the same draws.
design: model_errors
gains: rule
draws: 30
controllers: [slotine_li_gradient]
gradient_parameter_gain: 1.0
gradient_metric: euclidean
parameter_margin: null
rotor_bounds: null
