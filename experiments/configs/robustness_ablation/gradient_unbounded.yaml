# Ablation: the gradient full-parameter law at the rule's gains without bounds (the study bounds it).
design: model_errors
gains: rule
draws: 30
controllers: [slotine_li_gradient]
parameter_bound: null
rotor_bounds: null
