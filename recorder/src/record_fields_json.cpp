// hil-record-fields: writes the table of recorded quantities (hil/recorder/record_fields.hpp) as
// JSON on stdout, for the code that cannot include a C++ header: the dashboard and the independent
// MCAP check (tests/monitor/mcap-check/check.js). The output is kept in
// monitor/web/record_fields.json; the test recorder.fields_json fails when that file and the table
// differ. Regenerate with
//   hil-record-fields > monitor/web/record_fields.json
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "hil/recorder/record_fields.hpp"

int main() {
  using hil::common::kRecordFields;
  nlohmann::ordered_json out;
  out["about"] =
      "The columns of timeseries.csv, in order, and where the recorder takes each (generated "
      "from recorder/include/hil/recorder/record_fields.hpp by hil-record-fields: do not edit)";
  out["header"] = hil::common::kTimeseriesHeader;
  nlohmann::ordered_json columns = nlohmann::ordered_json::array();
  for (const auto& f : kRecordFields) {
    nlohmann::ordered_json c;
    c["column"] = f.column;
    c["unit"] = f.unit;
    c["topic"] = hil::common::source_topic(f.source);  // "": the step of the samples' stamp
    c["field"] = f.field;
    c["integer"] = f.integer;
    c["description"] = f.description;
    columns.push_back(c);
  }
  out["columns"] = columns;
  std::cout << out.dump(2) << '\n';
  return std::cout.good() ? 0 : 1;
}
