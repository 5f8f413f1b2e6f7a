# The clock master's logic in virtual time, with a fake transport and fake participants (no DDS).
hil_add_gtest(NAME clock_core_test SOURCES clock_core_test.cpp LIBS hil::clock_core LABELS unit
  TIMEOUT 60)
