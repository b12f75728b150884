# Loop statistics of the control task (funnelfc::hal::LoopStats).
# The same fields, types and order as struct LoopStats of sim_host/dds/idl/funnelfc.idl (kept identical by
# tests/ros2/test_funnelfc_msgs.py): the DDS wire layout is funnelfc's own.

uint64 periods
uint32 exec_min_ns
uint32 exec_max_ns
uint64 exec_total_ns
uint32 overruns
uint32 missed_deadlines
uint32 jitter_max_us
uint32[10] jitter_histogram  # bins: see funnelfc::hal::kJitterBinEdgesUs
float32 cpu_load
