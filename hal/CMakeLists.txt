# The HAL contract (concepts and records) and the host backend.
add_library(funnelfc_hal INTERFACE)
target_include_directories(funnelfc_hal INTERFACE include)

add_library(funnelfc_hal_host INTERFACE)
target_include_directories(funnelfc_hal_host INTERFACE host/include)
target_link_libraries(funnelfc_hal_host INTERFACE funnelfc_hal)
