# Distributed tests: hil-run and the four node executables as real processes over real Fast DDS.
# Each script re-runs itself inside a private network namespace (unshare -n) unless it already is in
# one; every wait is bounded; processes and /dev/shm files are cleaned up. Label: integration.
add_executable(hil-inject hil_inject.cpp)
target_link_libraries(hil-inject PRIVATE hil::node hil::warnings)
# A hostile participant (tests/distributed/containment.sh): the contract's types and the participant
# factory only, none of the nodes' code.
add_executable(hil-intruder hil_intruder.cpp)
target_link_libraries(hil-intruder PRIVATE hil::dds hil::warnings)
add_executable(hil-shm-check hil_shm_check.cpp)
target_link_libraries(hil-shm-check PRIVATE hil::launcher hil::warnings)
set_target_properties(hil-inject hil-intruder hil-shm-check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

set(HIL_DISTRIBUTED_TOOLS hil-run hil-clock hil-plant hil-actuator hil-actuator-passthrough hil-controller hil-sim hil-inject hil-intruder hil-shm-check hil-keystore)
set(HIL_DISTRIBUTED_ENV
  HIL_BIN=${CMAKE_BINARY_DIR}/bin
  HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests
  HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR})

# hil_distributed_test(NAME script [args...] TIMEOUT s)
function(hil_distributed_test name timeout script)
  add_test(NAME distributed.${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARGN})
  # RUN_SERIAL: a run is five busy processes; two at once on CI's two cores starve heartbeats
  # (500 ms limit) and fail runs that would pass.
  set_tests_properties(distributed.${name} PROPERTIES
    LABELS integration
    RUN_SERIAL TRUE
    TIMEOUT ${timeout}
    ENVIRONMENT "${HIL_DISTRIBUTED_ENV}")
endfunction()

# Bit-for-bit equality with hil-sim for every scenario file (Example 9 twice: two distributed runs
# identical).
file(GLOB HIL_SCENARIO_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/*.toml)
foreach(scenario ${HIL_SCENARIO_FILES})
  get_filename_component(stem ${scenario} NAME_WE)
  if(stem STREQUAL "example9-deadzone")
    hil_distributed_test(equals_sim.${stem} 240 equals_sim.sh ${scenario} --twice)
    # The opt-in shared-memory transport (docs/transports.md) carries a run just as well.
    hil_distributed_test(equals_sim.shm.${stem} 180 equals_sim.sh ${scenario} --shm)
    # The lockstep grant window (docs/lockstep.md): the same numbers at W = 1 (the clock on every
    # step's path), the default 4 (every test above) and the largest, 6.
    hil_distributed_test(window.1.${stem} 180 equals_sim.sh ${scenario} --window 1)
    hil_distributed_test(window.6.${stem} 180 equals_sim.sh ${scenario} --window 6)
  elseif(stem STREQUAL "example10-backlash")
    hil_distributed_test(equals_sim.${stem} 180 equals_sim.sh ${scenario})
    hil_distributed_test(window.1.${stem} 180 equals_sim.sh ${scenario} --window 1)
  else()
    hil_distributed_test(equals_sim.${stem} 180 equals_sim.sh ${scenario})
  endif()
endforeach()

# Started by hand, without the launcher; and hil-run --external plant with a hand-started plant.
hil_distributed_test(by_hand 180 by_hand.sh)
# The example participant of the framework (docs/architecture.md "Adding a participant").
hil_distributed_test(passthrough 120 passthrough.sh)
# Faults.
foreach(victim clock plant actuator controller)
  hil_distributed_test(kill_${victim} 120 kill.sh ${victim})
endforeach()
hil_distributed_test(sigint_launcher 120 sigint.sh)
hil_distributed_test(missing_participant 60 missing.sh)
hil_distributed_test(config_mismatch 60 mismatch.sh)
hil_distributed_test(rejected_samples 120 inject.sh)
hil_distributed_test(pause_resume 120 pause.sh)
# A hostile domain (docs/topics.md, "Who may write what"): a stranger's participant does its worst.
foreach(intrusion forge qos garbage churn)
  hil_distributed_test(containment.${intrusion} 150 containment.sh ${intrusion})
endforeach()
foreach(role plant clock)
  hil_distributed_test(containment.claim_${role} 150 containment.sh claim ${role})
endforeach()
# DDS Security (docs/security.md): keystore, secure run, unauthenticated and unpermitted peers.
foreach(case equals_sim unauthenticated permissions bad_files)
  hil_distributed_test(security.${case} 200 security.sh ${case})
endforeach()
foreach(victim clock plant actuator controller)
  hil_distributed_test(security.kill_${victim} 120 kill.sh ${victim} secure)
endforeach()
if(TARGET hil-plant-cyclone)  # the plant on Cyclone DDS pins its writers too
  hil_distributed_test(containment.forge.cyclone 150 containment.sh forge cyclone)
  hil_distributed_test(containment.forge.cyclone_slow 150 containment.sh forge cyclone_slow)
endif()
# Real-time mode: overruns (soft: identical to hil-sim; hard: the run aborts) and free-running rigs.
hil_distributed_test(realtime.stall_soft 120 realtime.sh stall soft)
hil_distributed_test(realtime.stall_hard 120 realtime.sh stall hard)
foreach(rig plant actuator controller)
  hil_distributed_test(realtime.rig_${rig} 120 realtime.sh rig ${rig})
endforeach()
# Rig mode a lab can trust (tests/distributed/rig.sh): each defect found with a hand-started rig.
foreach(rig_case ready_late rig_dies rig_freezes stale_soft stale_hard two_plants second_writer
                 late_external wrong_domain safe_neutral)
  hil_distributed_test(rig.${rig_case} 120 rig.sh ${rig_case})
endforeach()
