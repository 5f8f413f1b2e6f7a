# hil_record: the run folder (time series, metrics, figures), shared by hil-sim and the distributed
# run (no DDS). hil_record_fields: the table of recorded quantities (hil/recorder/record_fields.hpp,
# header-only: the standard library and the topic names), for code that reads the columns.
add_library(hil_record_fields INTERFACE)
target_include_directories(hil_record_fields INTERFACE include)
target_link_libraries(hil_record_fields INTERFACE hil::step hil::text)  # names.hpp, enum_names.hpp
add_library(hil::record_fields ALIAS hil_record_fields)

add_library(hil_record STATIC src/run_record.cpp)
target_include_directories(hil_record PUBLIC include)
target_link_libraries(hil_record PUBLIC hil::record_fields hil::scenario nlohmann_json::nlohmann_json
  PRIVATE hil::warnings)
add_library(hil::record ALIAS hil_record)

# hil_peer_status: what a participant's status heartbeats say (hil/recorder/peer_status.hpp,
# header-only, the generated types only), for hil-run's progress and outcome.
add_library(hil_peer_status INTERFACE)
target_include_directories(hil_peer_status INTERFACE include)
target_link_libraries(hil_peer_status INTERFACE hil::idl)
add_library(hil::peer_status ALIAS hil_peer_status)

# hil_recorder: the recorder of a distributed run (participant "recorder" in the lockstep barrier):
# per-step samples → StepRecord rows exactly as hil-sim assembles them → timeseries.csv and the
# metrics; every participant's status. Used by hil-run (in the barrier) and hil-monitor record (in
# the barrier under its own name, or a best-effort observer outside it).
add_library(hil_recorder STATIC src/recorder.cpp)
target_include_directories(hil_recorder PUBLIC include)
target_link_libraries(hil_recorder PUBLIC hil::node hil::peer_status hil::record hil::step PRIVATE hil::warnings)
add_library(hil::recorder ALIAS hil_recorder)

# hil-record-fields: the table of recorded quantities as JSON (monitor/web/record_fields.json), for
# the dashboard and the MCAP check, which are not C++.
add_executable(hil-record-fields src/record_fields_json.cpp)
target_link_libraries(hil-record-fields PRIVATE hil::record_fields nlohmann_json::nlohmann_json
                                                hil::warnings)
