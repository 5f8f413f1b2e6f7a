# The monitor (docs/monitor.md):
#   hil_monitor_format   readable text of every topic type
#   hil_monitor_metrics  live control metrics over a sliding window (pure: standard library only)
#   hil_monitor_live     the loop as an observer sees it: best-effort join of a step's topics
#   hil-monitor          list, echo, hz, watch, record, serve, report
add_library(hil_monitor_format STATIC src/format.cpp)
target_include_directories(hil_monitor_format PUBLIC include)
target_link_libraries(hil_monitor_format PUBLIC hil::node spdlog::spdlog PRIVATE hil::text hil::warnings)
add_library(hil::monitor_format ALIAS hil_monitor_format)

add_library(hil_monitor_metrics STATIC src/loop_metrics.cpp)
target_include_directories(hil_monitor_metrics PUBLIC include)
target_link_libraries(hil_monitor_metrics PRIVATE spdlog::spdlog hil::warnings)
add_library(hil::monitor_metrics ALIAS hil_monitor_metrics)

add_library(hil_monitor_live STATIC src/loop_tap.cpp src/observer.cpp)
target_include_directories(hil_monitor_live PUBLIC include)
target_link_libraries(hil_monitor_live PUBLIC hil::monitor_metrics hil::node PRIVATE hil::warnings)
add_library(hil::monitor_live ALIAS hil_monitor_live)

add_executable(hil-monitor src/main.cpp src/live_topics.cpp src/list.cpp src/echo.cpp src/hz.cpp
  src/watch.cpp src/record.cpp src/record_join.cpp src/record_capture.cpp src/record_finish.cpp
  src/record_mcap.cpp src/serve.cpp src/report.cpp)
target_link_libraries(hil-monitor PRIVATE hil::monitor_format hil::monitor_live hil::node
                                          hil::warnings)

# Each part's own build lines (one owner each): extra sources, libraries and assets.
include(${CMAKE_CURRENT_SOURCE_DIR}/record.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/serve.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/report.cmake OPTIONAL)
