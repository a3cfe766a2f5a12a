# The robustness study's model-error design for the two full-parameter laws, every gain by the rule
# (acpp_drake.gains), the natural law's gamma included: gamma = parameter_rate K_v. Overrides
# experiments/configs/robustness_lbr4p.yaml (the draws, periods, run lengths and bounds are its).
#   python experiments/robustness_lbr4p.py --config experiments/configs/robustness_full_parameter.yaml --out out/robustness_full_parameter
design: model_errors
gains: rule
controllers: [slotine_li_gradient, slotine_li_natural]
parameter_rate: 0.35    # rad / (N m s): gamma 30, 6.1, 3.0, 1.2, 0.61 at T = 1, 5, 10, 25, 50 ms
