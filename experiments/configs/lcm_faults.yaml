# The hardware path under faults (experiments/lcm_faults.py): the ACPP paper's set-point task at T = 5 ms over
# memq://, as experiments/configs/lcm_loop.yaml, with a seeded lossy status link (angles in rad, inertias in
# kg m^2, times in s). Every key is optional: a missing key keeps the default of the program.
model: lbr4p
q0: [0.0, 0.5235987755982988, 0.0, -1.7453292519943295, 0.0, 0.0, 0.0]         # [0, pi/6, 0, -5pi/9, 0, 0, 0]
q_d: [0.0, 1.5707963267948966, -1.5707963267948966, -1.7453292519943295, 0.0, 0.0, 0.0]  # [0, pi/2, -pi/2, -5pi/9, 0, 0, 0]
controller: acpp
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
period: 0.005
duration: 12.0          # the drop and delay runs (fault-free settling to 1e-3 rad: 9.63 s)
actuator_set: ott2008
watchdog_timeout: 0.05
position_margin: 0.05   # the controller's status checks (acpp_drake.hardware.safety.StatusChecks)
velocity_margin: 0.0
max_stamp_step: 1.0
drop_rates: [0.0, 0.01, 0.05, 0.1, 0.2]   # fraction of statuses lost
max_delays: [1, 2, 3]   # each status held back 0 ... max_delay status periods, in order
seeds: [0, 1, 2]
corrupt_at: 1.0         # one corruption per kind (acpp_drake.hardware.lossy_link.CORRUPTIONS)
outage_start: 1.0
outage_duration: 0.2
event_duration: 2.0     # the corruption and outage runs' length; they start at rest at q_d (the arm settled)
accuracy: 1.0e-8
workers: 2
smoke_duration: 2.0
