# hil-monitor report (docs/monitor-report.md). Included by monitor/CMakeLists.txt.
#   hil_monitor_report  run folders -> one HTML page with inline SVG figures (pure: no DDS)
add_library(hil_monitor_report STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src/report_data.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/report_html.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/svg_plot.cpp)
target_include_directories(hil_monitor_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_monitor_report
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus hil::text hil::record_fields hil::warnings)
add_library(hil::monitor_report ALIAS hil_monitor_report)

target_link_libraries(hil-monitor PRIVATE hil::monitor_report hil::record)
