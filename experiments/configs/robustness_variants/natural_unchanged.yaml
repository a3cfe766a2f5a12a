# Ablation on the robustness study's first draws: the natural full-parameter law at the rule's gains, unchanged
# (the committed study of 2026-12 before issue 22: gamma 1, trust region 0.02 nepers per sample, no bounds).
design: model_errors
gains: rule
draws: 30
controllers: [slotine_li_natural]
parameter_gain: 1.0
parameter_rate: null                  # gamma 1 at every period, not the rule's
max_rate: null
max_step: 0.02
parameter_margin: null
rotor_bounds: null
