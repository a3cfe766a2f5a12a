# The natural full-parameter law (every link's 10 inertial parameters and the 7 rotor inertias, log-det steps;
# acpp_drake.controllers.InertialParameterAdaptiveController, compiled backend) behind the LCM interface at the
# driver's 5 ms, and paced in real time at 200 Hz and 1 kHz with --realtime (issue 23). Overrides
# experiments/configs/lcm_loop.yaml; the set-point and gains are the ACPP paper's.
controller: slotine_li_natural
parameter_gain: 10.0        # the robustness study's natural-law settings (configs/robustness_lbr4p.yaml)
max_rate: 4.0
rotor_bounds: [0.015, 20.0]
realtime_periods: [0.005, 0.001]
