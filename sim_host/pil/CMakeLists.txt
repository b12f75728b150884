# The host's end of processor-in-the-loop: QEMU running a -pil image, its UART on a UNIX socket, and the
# lockstep SENSOR → MOTOR + TELEMETRY exchange of the PIL wire protocol (funnel-sim --pil builds on it).
add_library(funnelfc_pil STATIC src/pil_link.cpp)
target_include_directories(funnelfc_pil PUBLIC include)
target_link_libraries(funnelfc_pil PUBLIC funnelfc_protocol Threads::Threads PRIVATE funnelfc_text funnelfc_host_flags)
