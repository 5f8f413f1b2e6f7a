# The monitor: hil::monitor_format (readable text of every topic type) and hil-monitor (list, echo,
# hz). docs/monitor.md.
add_library(hil_monitor_format STATIC src/format.cpp)
target_include_directories(hil_monitor_format PUBLIC include)
target_link_libraries(hil_monitor_format PUBLIC hil::node spdlog::spdlog PRIVATE hil::warnings)
add_library(hil::monitor_format ALIAS hil_monitor_format)

add_executable(hil-monitor src/main.cpp)
target_link_libraries(hil-monitor PRIVATE hil::monitor_format hil::node hil::warnings)
