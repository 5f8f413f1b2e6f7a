# hil_actuator_core: the actuator-nonlinearity emulator of Lv et al. (2016) eqs (2)-(6), (48),
# (49), plus saturation, rate limit and servo lag. Standard library only (no DDS, no I/O).
add_library(hil_actuator_core
  src/stages.cpp
  src/chain.cpp)
add_library(hil::actuator_core ALIAS hil_actuator_core)
target_include_directories(hil_actuator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(hil_actuator_core PUBLIC cxx_std_17)
target_link_libraries(hil_actuator_core PRIVATE hil::warnings)
