# The natural full-parameter law (every link's 10 inertial parameters and the 7 rotor inertias, log-det steps;
# acpp_drake.controllers.InertialParameterAdaptiveController, compiled backend) behind the LCM interface, and
# paced at 1 kHz with --realtime (issue 23). Overrides experiments/configs/lcm_loop.yaml; the set-point and gains
# are the ACPP paper's.
controller: slotine_li_natural
realtime_periods: [0.001]
