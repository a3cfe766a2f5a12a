# Ablation: as natural_bounded.yaml with gamma 10: the study's recommended law (its default config).
design: model_errors
gains: rule
draws: 30
controllers: [slotine_li_natural]
parameter_gain: 10.0
max_rate: 4.0
parameter_bound: 9.0
rotor_bounds: [0.015, 20.0]
