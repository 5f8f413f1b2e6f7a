# docker/: checks that need no Docker engine (none runs on the CI machines). Label: unit, except
# docker.compose_emulated (integration, below).
#   docker.compose_config   docker-compose config -q, then the five services, the bridge network,
#                           fixed addresses, every participant a discovery-server client of the server
#   docker.compose_flags    every option a service passes is accepted by its executable (--help)
#   docker.dockerfile_lint  FROM debian:bookworm only, apt-get by package name, no downloader, and the
#                           runtime packages provide every shared library the executables link
# Exit 77 (skipped): docker-compose (Debian package, installed by scripts/install-deps.sh) is absent,
# or (compose_flags) the executables are not built.
find_program(HIL_PYTHON3 python3)
if(NOT HIL_PYTHON3)
  message(STATUS "tests/docker: python3 not found, docker tests not registered")
  return()
endif()

add_test(NAME docker.compose_config
  COMMAND ${HIL_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_compose.py ${PROJECT_SOURCE_DIR})
add_test(NAME docker.compose_flags
  COMMAND ${HIL_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_compose.py ${PROJECT_SOURCE_DIR}
          --flags ${CMAKE_BINARY_DIR}/bin)
add_test(NAME docker.dockerfile_lint
  COMMAND ${HIL_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/lint_dockerfile.py ${PROJECT_SOURCE_DIR}
          ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(docker.compose_config docker.compose_flags PROPERTIES
  LABELS unit TIMEOUT 120 SKIP_RETURN_CODE 77)
set_tests_properties(docker.dockerfile_lint PROPERTIES
  LABELS unit TIMEOUT 240 SKIP_RETURN_CODE 77)

# The compose topology without Docker: one network namespace per service on a bridge, each running
# its service's command from `docker-compose config` (tests/docker/emulate_compose.sh). Needs root
# (unshare, ip netns) and the built executables, else skipped. Label: integration.
add_test(NAME docker.compose_emulated
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/emulate_compose.sh)
set_tests_properties(docker.compose_emulated PROPERTIES
  LABELS integration RUN_SERIAL TRUE TIMEOUT 240 SKIP_RETURN_CODE 77
  ENVIRONMENT "HIL_BIN=${CMAKE_BINARY_DIR}/bin;HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
