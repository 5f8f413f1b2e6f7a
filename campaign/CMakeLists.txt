# hil_campaign_core: the pure part of robustness campaigns (issue 16, docs/campaigns.md): campaign
# files, dispersions and their seeding, case overrides for the scenario loader, pass criteria on
# metrics.json and the confidence bound on the pass probability (no DDS, no runner).
add_library(hil_campaign_core STATIC src/campaign.cpp src/distribution.cpp src/bound.cpp)
target_include_directories(hil_campaign_core PUBLIC include)
target_link_libraries(hil_campaign_core
  PUBLIC hil::scenario hil::record nlohmann_json::nlohmann_json
  PRIVATE hil::text tomlplusplus::tomlplusplus hil::warnings)
add_library(hil::campaign_core ALIAS hil_campaign_core)
target_sources(hil_campaign_core PRIVATE src/results.cpp)

# hil_campaign: running the cases (the backends) and the report; hil-campaign, the thin executable.
add_library(hil_campaign STATIC src/runner.cpp src/report_html.cpp)
target_include_directories(hil_campaign PUBLIC include)
target_link_libraries(hil_campaign
  PUBLIC hil::campaign_core
  PRIVATE hil::sim hil::monitor_report hil::process spdlog::spdlog hil::warnings)
add_library(hil::campaign ALIAS hil_campaign)

add_executable(hil-campaign src/hil_campaign_main.cpp)
target_link_libraries(hil-campaign PRIVATE hil::campaign hil::process hil::record hil::warnings)
