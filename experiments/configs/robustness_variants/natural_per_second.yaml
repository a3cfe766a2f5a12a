# Ablation: as natural_unchanged.yaml with the trust region per second (4 nepers/s) instead of per sample.
design: model_errors
gains: rule
draws: 30
controllers: [slotine_li_natural]
parameter_gain: 1.0
parameter_rate: null                  # gamma 1 at every period, not the rule's
max_rate: 4.0
parameter_margin: null
rotor_bounds: null
