cmake_minimum_required(VERSION 3.22)
project(hil_testbench VERSION 0.1.0 LANGUAGES C CXX)

# A DDS-distributed hardware-in-the-loop testbench: plant, actuator emulator and controller as
# separate Fast DDS processes under a shared clock. See README.md and docs/architecture.md.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HIL_WERROR "Treat compiler warnings in project code as errors" OFF)
option(HIL_BUILD_TESTS "Build the unit and integration tests" ON)
option(HIL_BUILD_BENCH "Build the benchmarks" ON)
option(HIL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(HilWarnings)

if(HIL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Pure libraries need only these two.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)

# DDS and the process conventions.
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)  # the keystore's checks (docs/security.md); Fast DDS's plugins use it too

# The layers, bottom up (docs/architecture.md): the pure cores (no DDS), the contract, the bottom
# plumbing (common/), the scenario's assembly of the cores, the run folder and the recorder, the
# runners, then the participant programs and the tools above them.
add_subdirectory(plant)
add_subdirectory(actuator)
add_subdirectory(controller)
add_subdirectory(clock)  # hil_clock_core, the clock's logic (no DDS); hil-clock is in participants/
add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(scenario)  # hil_scenario: scenario files -> the cores (no DDS)
add_subdirectory(sim)
add_subdirectory(campaign)  # campaign files, dispersions, the confidence bound (docs/campaigns.md)
# The participant programs (hil-plant, hil-plant-cyclone, hil-actuator, hil-controller, hil-clock)
# and their framework hil_node.
add_subdirectory(participants)
add_subdirectory(recorder)  # hil_record (run folder, no DDS) and hil_recorder (the distributed run's)
add_subdirectory(launcher)
add_subdirectory(tools)
add_subdirectory(monitor)

if(HIL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(HIL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
