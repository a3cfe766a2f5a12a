# Ablation: as natural_per_second.yaml with the estimates bounded (below the largest body the model error allows
# x 4, rotor_bounds); the default study adds gamma 10 on the same draws (its first 30).
design: model_errors
gains: rule
draws: 30
controllers: [slotine_li_natural]
parameter_gain: 1.0
parameter_rate: null                  # gamma 1 at every period, not the rule's
max_rate: 4.0
parameter_margin: 4.0
rotor_bounds: [0.015, 20.0]
