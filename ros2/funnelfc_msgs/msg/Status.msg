# Vehicle status, topic rt/<ns>/status: at 10 Hz and on every change.
# The same fields, types and order as struct Status of sim_host/dds/idl/funnelfc.idl (kept identical by
# tests/ros2/test_funnelfc_msgs.py): the DDS wire layout is funnelfc's own.

# Task modes (funnelfc::hal::TaskMode), of the field mode
uint8 MODE_DISARMED=0
uint8 MODE_ARMED=1
uint8 MODE_FAILSAFE=2
# Fault flags of fault_flags (bit masks)
uint32 FAULT_ROTOR_EFFICIENCY=1  # a rotor's true efficiency is below 1
uint32 FAULT_DISTURBANCE=2  # a scenario disturbance is acting
uint32 FAULT_FAILSAFE=4  # the task is in failsafe

uint32 status_sequence  # count of status samples
uint64 timestamp_us  # task clock when the status was reported [us]
uint8 mode  # MODE_*
bool running  # START applied, STOP or DISARM not yet
uint8 failsafe_reason  # funnelfc::hal::FailsafeReason
uint32 fault_flags  # FAULT_*
uint32 funnel_events
uint32 saturated_steps
LoopStats loop
uint32 telemetry_drops  # refused by the task's sink
uint64 telemetry_queue_drops  # refused by the DDS publisher's queue (full)
uint64 telemetry_published  # telemetry samples written
uint16 telemetry_decimation
uint32 commands_accepted
uint32 commands_rejected
uint32 last_accepted_sequence  # 0: none yet
uint32 last_applied_sequence  # the last accepted command the vehicle has carried out
uint32 last_rejected_sequence  # 0: none yet
string<=255 last_rejection_reason  # one line naming the field, the value and what is allowed
uint32 last_failed_sequence  # 0: none; the vehicle failed after accepting commands up to this one
string<=255 last_failure_reason  # one line: why the vehicle stopped (its run's error)
