# A ground command, topic rt/<ns>/command. sequence_number must exceed the last accepted one (Status).
# The same fields, types and order as struct Command of sim_host/dds/idl/funnelfc.idl (kept identical by
# tests/ros2/test_funnelfc_msgs.py): the DDS wire layout is funnelfc's own.

# Command kinds, of the field kind (the IDL's enum CommandKind: the same 32-bit value on the wire)
uint32 ARM=0
uint32 DISARM=1
uint32 START=2
uint32 STOP=3
uint32 SET_SCENARIO=4
uint32 SET_SETPOINT=5

uint32 sequence_number
uint32 kind
string<=255 scenario_path  # SET_SCENARIO: a scenario file on the vehicle's host
float32[3] position_m  # SET_SETPOINT: x, y, z [m]
float32 yaw_rad  # SET_SETPOINT [rad]
