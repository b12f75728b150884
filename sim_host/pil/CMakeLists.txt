# The host's end of processor-in-the-loop: QEMU running a -pil image, its UART on a UNIX socket, and the
# lockstep SENSOR → MOTOR + TELEMETRY exchange of the PIL wire protocol (funnel-sim --pil builds on it).
add_library(funnelfc_pil STATIC src/pil_link.cpp)
target_include_directories(funnelfc_pil PUBLIC include)
target_link_libraries(funnelfc_pil PUBLIC funnelfc_protocol Threads::Threads PRIVATE funnelfc_text funnelfc_host_flags)

# The remote task that flies a -pil image against the run core's plant (funnel-sim --pil).
add_library(funnelfc_pil_run STATIC src/pil_run.cpp)
target_link_libraries(funnelfc_pil_run PUBLIC funnelfc_pil funnelfc_sim PRIVATE funnelfc_protocol funnelfc_host_flags)
