# The ACPP paper's set-point task at T = 5 ms over Drake's iiwa LCM interface (angles in rad, inertias in
# kg m^2, times in s). Read by experiments/lcm_loop.py, lcm_station.py and lcm_controller.py. Every key is
# optional: a missing key keeps the default of experiments/lcm_loop.py, an unknown key is an error.
model: lbr4p            # a shipped name, a URDF/SDFormat file or a YAML arm spec (a relative path: from this folder)
q0: [0.0, 0.5235987755982988, 0.0, -1.7453292519943295, 0.0, 0.0, 0.0]         # [0, pi/6, 0, -5pi/9, 0, 0, 0]
q_d: [0.0, 1.5707963267948966, -1.5707963267948966, -1.7453292519943295, 0.0, 0.0, 0.0]  # [0, pi/2, -pi/2, -5pi/9, 0, 0, 0]
controller: acpp        # any joint-space law of acpp_drake.studies.specs.CONTROLLERS
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
period: 0.005           # the law's period; the station's status period is the driver's 5 ms
duration: 20.0
actuator_set: ott2008   # the true plant's reflected rotor inertia (the URDF's own values)
true_reflected_inertia_scale: 1.0
watchdog_timeout: 0.05  # zero torque, latched, once no new status has arrived for this long
status_wait: 10.0       # wall-clock seconds the controller waits for a first status before it gives up
position_margin: 0.05   # the status checks (acpp_drake.hardware.safety): positions within the file's limits + this,
velocity_margin: 0.0    # speeds within its velocity limits x (1 + this), stamps at most max_stamp_step ahead
max_stamp_step: 1.0
torque_rate_limit: null # [N m/s] per joint (libfranka enforces 1000 on a Panda); null: none
link_faults: null       # the station's seeded lossy status link (acpp_drake.hardware.lossy_link.LinkFaults); null: perfect
status_channel: IIWA_STATUS
command_channel: IIWA_COMMAND
compiled: false         # lcm_controller.py: run the law as Drake C++ systems (lcm_loop.py runs both)
station_lead: 10.0      # lcm_station.py runs this much longer than duration, to start the controller in
realtime_periods: [0.005, 0.001]   # --realtime: the law at 200 Hz and 1 kHz
realtime_duration: 20.0
realtime_attempts: 3    # a paced run is repeated until the machine's other processes used at most
quiet_cores: 0.25       # this many cores meanwhile; the quietest attempt is reported
accuracy: 1.0e-8
workers: 2              # processes for the direct runs
smoke_duration: 2.0
