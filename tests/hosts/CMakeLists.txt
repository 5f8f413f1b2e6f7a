# Separate-hosts tests: the clock (in hil-run, with the recorder), the plant, the actuator and the
# controller each on a host of its own, i.e. a network namespace (and hostname) of its own, linked by
# veth pairs to a bridge; UDP only (lan profile, and a client of a Fast DDS discovery server). Each
# script re-runs itself inside a private network namespace (unshare -n) unless it already is in one,
# so no packet can reach the machine's real network. Needs root (ip netns); skipped (77) otherwise.
set(HIL_HOSTS_ENV
  HIL_BIN=${CMAKE_BINARY_DIR}/bin
  HIL_TEST_BIN=${CMAKE_BINARY_DIR}/tests
  HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR})

# hil_hosts_test(NAME TIMEOUT script [args...])
function(hil_hosts_test name timeout script)
  add_test(NAME hosts.${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARGN})
  # RUN_SERIAL: five busy processes (six with the server) on CI's two cores.
  set_tests_properties(hosts.${name} PROPERTIES
    LABELS integration
    RUN_SERIAL TRUE
    TIMEOUT ${timeout}
    SKIP_RETURN_CODE 77
    ENVIRONMENT "${HIL_HOSTS_ENV}")
endfunction()

# Example 9 across four hosts: lan profile (every host lists the others as peers), then a client of
# a discovery server on a fifth host (no multicast, no peers). Both byte-identical to hil-sim.
hil_hosts_test(lan.example9-deadzone 120 separate_hosts.sh lan
  ${PROJECT_SOURCE_DIR}/scenarios/example9-deadzone.toml)
hil_hosts_test(discovery_server.example9-deadzone 120 separate_hosts.sh discovery-server
  ${PROJECT_SOURCE_DIR}/scenarios/example9-deadzone.toml)
# The same over lan with DDS Security on every process (docs/security.md).
hil_hosts_test(lan_secure.example9-deadzone 150 separate_hosts.sh lan
  ${PROJECT_SOURCE_DIR}/scenarios/example9-deadzone.toml secure)
