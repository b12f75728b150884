# One control period, topic rt/<ns>/telemetry (funnel-sim --dds). Units are in the field names.
# The same fields, types and order as struct Telemetry of sim_host/dds/idl/funnelfc.idl (kept identical by
# tests/ros2/test_funnelfc_msgs.py): the DDS wire layout is funnelfc's own.

# Task modes (funnelfc::hal::TaskMode), of the field mode
uint8 MODE_DISARMED=0
uint8 MODE_ARMED=1
uint8 MODE_FAILSAFE=2

uint64 sample_sequence  # publisher's count of offered snapshots; gaps are losses
uint16 decimation  # every decimation-th snapshot is published
uint64 enqueue_time_ns  # CLOCK_MONOTONIC of the publishing host at publish() [ns]
uint64 timestamp_us  # task clock of the period [us]
uint32 step  # control periods run since arming
float32 time_s  # controller time since arming [s]
uint8 mode  # MODE_*
uint8 failsafe_reason  # funnelfc::hal::FailsafeReason
uint8 saturated  # the mixer limited this period's request
uint8 funnel_event_mask  # bit c: channel c reached its funnel guard this period
uint8 tilt_limited
float32[3] position_m
float32[3] velocity_m_s
float32[3] attitude_rad  # roll, pitch, yaw
float32[3] attitude_rate_rad_s
uint64 imu_timestamp_us  # the raw IMU sample the estimator read [us] (zeros on the true state)
float32[3] gyro_rad_s  # body rate [rad/s]
float32[3] accel_m_s2  # specific force [m/s^2]
uint64 fix_timestamp_us  # the latest pose fix: its measurement time [us]
uint32 fix_sequence
float32[3] fix_position_m
float32 fix_yaw_rad
float32[3] fix_velocity_m_s
uint8 fix_has_velocity
float32[3] gyro_bias_rad_s  # the estimator's biases
float32[3] accel_bias_m_s2
float32[4] innovation  # x, y, z [m], yaw [rad] of the last fix
uint32 fixes_fused
uint32 fixes_rejected
uint8 fix_outcome  # funnelfc::estimation::FixOutcome
uint64 sample_timestamp_us  # timestamp of the sensor sample used [us]
float32[6] reference  # x_d, y_d, z_d [m], roll_d, pitch_d, yaw_d [rad]
float32[6] error  # e = v - v_d
float32[6] delta  # funnel half-width
float32[6] xi  # transformed error
float32[6] surface  # sliding variable S
float32[3] accel_cmd_m_s2  # U1x, U1y, U1z
float32 thrust_n  # U1
float32[3] torque_nm  # U2, U3, U4
float32[4] rotor_speed_rad_s
float32[4] motor_command  # normalized [0, 1]
float32[4] efficiency  # plant's true rotor efficiencies rho1..rho4
float32[3] true_position_m  # plant's true position [m] (the task's may be an estimate)
float32[3] true_attitude_rad  # plant's true roll, pitch, yaw [rad]
uint32 funnel_events  # since start, all channels
uint32 saturated_steps  # since start
uint32 telemetry_drops  # snapshots the task's sink refused, since start
