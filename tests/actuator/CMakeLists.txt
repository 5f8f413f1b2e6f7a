hil_add_gtest(NAME actuator_core_test
  SOURCES stages_test.cpp chain_test.cpp
  LIBS hil::actuator_core)
