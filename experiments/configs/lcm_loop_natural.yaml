# The natural full-parameter law (every link's 10 inertial parameters and the 7 rotor inertias, log-det steps;
# acpp_drake.controllers.InertialParameterAdaptiveController, compiled backend) behind the LCM interface at the
# driver's 5 ms. Overrides experiments/configs/lcm_loop.yaml; the set-point and gains are the ACPP paper's.
# With --realtime the station-and-controller loop runs, but the controller-alone timing run (its scripted
# driver holds the arm at q0) drives this law's estimates open loop until the divergence guard stops it
# (t = 2.9 s): that measurement needs a law whose estimates stay bounded without the arm.
controller: slotine_li_natural
parameter_gain: 10.0        # the robustness study's natural-law settings (configs/robustness_lbr4p.yaml)
max_rate: 4.0
rotor_bounds: [0.015, 20.0]
realtime_periods: [0.005]
