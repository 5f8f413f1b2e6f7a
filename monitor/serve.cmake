# hil-monitor serve (docs/monitor-dashboard.md): cpp-httplib, and the page compiled into the binary.
#   hil_monitor_serve  the dashboard's history and embedded assets (no DDS, no HTTP: unit-testable)

# Debian's cpp-httplib is a compiled library (libcpp-httplib.so); its header must see the same
# feature macros as the library was built with, or the classes' layouts differ. pkg-config gives
# them; without pkg-config, the ones of Debian 12's package.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(HIL_HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
endif()
if(TARGET PkgConfig::HIL_HTTPLIB)
  set(hil_httplib PkgConfig::HIL_HTTPLIB)
else()
  find_library(HIL_HTTPLIB_LIBRARY NAMES cpp-httplib REQUIRED)
  add_library(hil_httplib INTERFACE)
  target_link_libraries(hil_httplib INTERFACE ${HIL_HTTPLIB_LIBRARY} Threads::Threads)
  target_compile_definitions(hil_httplib INTERFACE CPPHTTPLIB_OPENSSL_SUPPORT
    CPPHTTPLIB_ZLIB_SUPPORT CPPHTTPLIB_BROTLI_SUPPORT)
  set(hil_httplib hil_httplib)
endif()

# dygraphs from Debian's libjs-dygraphs (a build dependency only: see web/embed.cmake for why).
set(HIL_DYGRAPHS_DIR /usr/share/javascript/dygraphs CACHE PATH "where dygraph.min.js is")
set(hil_web ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(hil_assets
  "/index.html|${hil_web}/index.html|text/html"
  "/dashboard.js|${hil_web}/dashboard.js|text/javascript"
  "/dashboard.css|${hil_web}/dashboard.css|text/css"
  "/dygraph.min.js|${HIL_DYGRAPHS_DIR}/dygraph.min.js|text/javascript"
  "/dygraph.min.css|${HIL_DYGRAPHS_DIR}/dygraph.min.css|text/css")
set(hil_asset_files)
foreach(asset IN LISTS hil_assets)
  string(REPLACE "|" ";" fields "${asset}")
  list(GET fields 1 path)
  list(APPEND hil_asset_files ${path})
endforeach()
set(hil_assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/serve_assets.cpp)
# The list goes through the command line with "^" between assets (a ";" would split the argument).
string(REPLACE ";" "^" hil_assets_arg "${hil_assets}")
add_custom_command(OUTPUT ${hil_assets_cpp}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND ${CMAKE_COMMAND} -DOUT=${hil_assets_cpp} "-DASSETS=${hil_assets_arg}" -P ${hil_web}/embed.cmake
  DEPENDS ${hil_asset_files} ${hil_web}/embed.cmake
  COMMENT "Embedding the dashboard's page and dygraphs"
  VERBATIM)

add_library(hil_monitor_serve STATIC src/serve_history.cpp ${hil_assets_cpp})
target_include_directories(hil_monitor_serve PUBLIC include)
target_link_libraries(hil_monitor_serve PUBLIC spdlog::spdlog PRIVATE hil::warnings)
add_library(hil::monitor_serve ALIAS hil_monitor_serve)

target_link_libraries(hil-monitor PRIVATE hil::monitor_serve ${hil_httplib} nlohmann_json::nlohmann_json)
