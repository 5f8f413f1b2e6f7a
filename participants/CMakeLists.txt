# The participant programs of a distributed run, and the node framework they share. Each program
# is a thin shell around a pure core (plant/, actuator/, controller/) or the clock core (clock/);
# none includes or builds another's files (scripts/check-deps.py).
add_subdirectory(framework)      # hil_node: the lockstep runtime (docs/lockstep.md)
add_subdirectory(plant)          # hil-plant
add_subdirectory(plant-cyclone)  # hil-plant-cyclone on Cyclone DDS (HIL_WITH_CYCLONE, default ON)
add_subdirectory(actuator)       # hil-actuator
add_subdirectory(controller)     # hil-controller
add_subdirectory(passthrough-actuator)  # hil-actuator-passthrough: the example participant
add_subdirectory(clock)          # hil-clock
