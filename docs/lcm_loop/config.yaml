q_d: [0.0, 1.5707963267948966, -1.5707963267948966, -1.7453292519943295, 0.0, 0.0,
  0.0]
kp: 9.0
kv: 6.0
alpha: 1.5
adaptation_gain: 0.15
beta: 0.015
initial_estimate: [0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02]
q0: [0.0, 0.5235987755982988, 0.0, -1.7453292519943295, 0.0, 0.0, 0.0]
controller: acpp
period: 0.005
duration: 20.0
actuator_set: ott2008
true_reflected_inertia_scale: 1.0
watchdog_timeout: 0.05
status_wait: 10.0
status_channel: IIWA_STATUS
command_channel: IIWA_COMMAND
compiled: false
station_lead: 10.0
realtime_periods: [0.005, 0.001]
realtime_duration: 20.0
realtime_attempts: 3
quiet_cores: 0.25
accuracy: 1.0e-08
workers: 2
smoke_duration: 2.0
