# hil_warnings: an interface target every project-owned target links, so warnings apply to our code
# and not to fastddsgen's generated sources.
add_library(hil_warnings INTERFACE)
target_compile_options(hil_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2
  -Wimplicit-fallthrough)
if(HIL_WERROR)
  target_compile_options(hil_warnings INTERFACE -Werror)
endif()
add_library(hil::warnings ALIAS hil_warnings)
