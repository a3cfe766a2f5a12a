# Ablation: as natural_per_second.yaml with the estimates bounded (parameter_bound 9 nepers, rotor_bounds).
design: model_errors
gains: rule
draws: 30
controllers: [slotine_li_natural]
parameter_gain: 1.0
max_rate: 4.0
parameter_bound: 9.0
rotor_bounds: [0.015, 20.0]
