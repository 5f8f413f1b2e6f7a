// The recorded quantities of a step, declared once (docs/metrics.md, "Adding a recorded quantity").
// Header-only and without DDS: the CSV writer, the distributed recorder, hil-sim's runner, the
// report and the JSON the MCAP check reads all iterate over this one list.
//
// Each line of HIL_RECORD_FIELDS is one column of timeseries.csv, in column order:
//   X(column, type, unit, topic, field, in_process, description)
//   column       the StepRecord member and the CSV header text
//   type         double (written in shortest round-trip form) or an unsigned integer (decimal)
//   unit         SI unit of the value as recorded; "-" for none, "bits" for a flag word
//   topic        where the distributed recorder takes it (recorder/src/recorder.cpp):
//                  plant_state      hil/plant/state
//                  actuator_output  hil/actuator/output
//                  diagnostics      hil/controller/diagnostics
//                  stamp            the step k itself (the samples' stamp.step)
//   field        the IDL field of that topic's sample the value is copied from
//   in_process   where hil-sim's runner takes it (sim/src/in_process_runner.cpp):
//                  law     the controller::Diagnostics member named `field`
//                  plant   the plant::State member named `field`
//                  runner  computed by the runner itself, written out there
//   description  what it is (the paper's equation where one applies)
//
// Why a macro: the list must be both data (names, units, sources for the CSV header, the report and
// the JSON) and code (StepRecord's members, the recorder's copy out of typed DDS samples whose
// accessors cannot be looked up by a string). C++17 has no reflection, so one list expanded in each
// place is the only way to declare a quantity once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>
#include <type_traits>

#include "hil/common/enum_names.hpp"
#include "hil/common/names.hpp"

// clang-format off
#define HIL_RECORD_FIELDS(X) \
  X(step,          std::uint64_t, "-",     stamp,           step,          runner, "step index k") \
  X(t_s,           double,        "s",     stamp,           step,          runner, "t_k = k dt (from integer ns)") \
  X(gamma_d_rad,   double,        "rad",   diagnostics,     gamma_d_rad,   runner, "reference gamma_d(t_k)") \
  X(gamma_rad,     double,        "rad",   plant_state,     gamma_rad,     plant,  "flight-path angle gamma = x1 at t_k (1)") \
  X(theta_rad,     double,        "rad",   plant_state,     theta_rad,     plant,  "pitch angle theta = x2 at t_k (1)") \
  X(q_radps,       double,        "rad/s", plant_state,     q_radps,       plant,  "pitch rate q = x3 at t_k (1)") \
  X(alpha_rad,     double,        "rad",   plant_state,     alpha_rad,     runner, "angle of attack theta - gamma") \
  X(u_rad,         double,        "rad",   diagnostics,     u_rad,         runner, "command u_k that left the controller") \
  X(delta_rad,     double,        "rad",   actuator_output, delta_rad,     runner, "actuator output delta_k, held over [t_k, t_k + dt]") \
  X(e1_rad,        double,        "rad",   diagnostics,     e1_rad,        law,    "e1 = gamma - gamma_d") \
  X(e2_rad,        double,        "rad",   diagnostics,     e2_rad,        law,    "e2 = theta - alpha_2f") \
  X(e3_radps,      double,        "rad/s", diagnostics,     e3_radps,      law,    "e3 = q - alpha_3f") \
  X(alpha1_rad,    double,        "rad",   diagnostics,     alpha1_rad,    law,    "virtual control alpha1 (15)") \
  X(alpha2_radps,  double,        "rad/s", diagnostics,     alpha2_radps,  law,    "virtual control alpha2 (19)") \
  X(alpha2f_rad,   double,        "rad",   diagnostics,     alpha2f_rad,   law,    "filter state alpha_2f (17)") \
  X(alpha3f_radps, double,        "rad/s", diagnostics,     alpha3f_radps, law,    "filter state alpha_3f (21)") \
  X(zeta,          double,        "-",     diagnostics,     zeta,          law,    "Nussbaum argument zeta (24)") \
  X(nussbaum,      double,        "-",     diagnostics,     nussbaum,      law,    "Nussbaum gain N(zeta) (23)") \
  X(delta_hat1,    double,        "rad/s", diagnostics,     delta_hat1,    law,    "robust-term estimate delta_hat_1 (16)") \
  X(delta_hat2,    double,        "rad/s", diagnostics,     delta_hat2,    law,    "robust-term estimate delta_hat_2 (20)") \
  X(delta_hat3,    double,        "rad/s^2", diagnostics,   delta_hat3,    law,    "robust-term estimate delta_hat_3 (25)") \
  X(w1_norm,       double,        "-",     diagnostics,     w1_norm,       law,    "||W_hat_1|| (16)") \
  X(w2_norm,       double,        "-",     diagnostics,     w2_norm,       law,    "||W_hat_2|| (20)") \
  X(w3_norm,       double,        "-",     diagnostics,     w3_norm,       law,    "||W_hat_3|| (25)") \
  X(d_w_radps,     double,        "rad/s", plant_state,     d_w_radps,     runner, "disturbance d_w(t_k) on gamma-dot (truth)") \
  X(d_n_radps2,    double,        "rad/s^2", plant_state,   d_n_radps2,    runner, "disturbance d_n(t_k) on q-dot (truth)") \
  X(guard_flags,   std::uint32_t, "bits",  diagnostics,     guard_flags,   law,    "controller guard bits: 1 non-finite held, 2 clipped, 4 state non-finite, 8 invalid dt") \
  X(actuator_status, std::uint32_t, "bits", actuator_output, status,      runner, "actuator bits: 1 dead band, 2 backlash holding, 4 saturated, 8 rate limited")
// clang-format on

namespace hil::common {

// Everything recorded about step k, one member per line of HIL_RECORD_FIELDS, in column order.
struct StepRecord {
#define HIL_RECORD_MEMBER(column, type, ...) type column = 0;
  HIL_RECORD_FIELDS(HIL_RECORD_MEMBER)
#undef HIL_RECORD_MEMBER
};

// Where the distributed recorder takes a column from.
enum class RecordSource { kStamp, kPlantState, kActuatorOutput, kDiagnostics };

// The topic of a source; "" for the stamp (every sample of the step carries it).
constexpr const char* source_topic(RecordSource source) {
  constexpr common::EnumName<RecordSource> kTopics[] = {
      {RecordSource::kPlantState, topics::kPlantState},
      {RecordSource::kActuatorOutput, topics::kActuatorOutput},
      {RecordSource::kDiagnostics, topics::kDiagnostics}};
  return common::name_of(source, kTopics, "");
}

// One line of the table as data.
struct RecordField {
  const char* column;
  const char* unit;
  RecordSource source;
  const char* field;       // the IDL field of the source topic's sample ("step": stamp.step)
  bool integer;            // written as a decimal integer, else in shortest round-trip form
  const char* in_process;  // "law", "plant" or "runner" (see above)
  const char* description;
};

namespace detail {
constexpr RecordSource record_source_stamp = RecordSource::kStamp;
constexpr RecordSource record_source_plant_state = RecordSource::kPlantState;
constexpr RecordSource record_source_actuator_output = RecordSource::kActuatorOutput;
constexpr RecordSource record_source_diagnostics = RecordSource::kDiagnostics;
}  // namespace detail

#define HIL_RECORD_FIELD_DATA(column, type, unit, topic, field, in_process, description) \
  RecordField{#column,                                                                   \
              unit,                                                                      \
              ::hil::common::detail::record_source_##topic,                              \
              #field,                                                                    \
              !std::is_floating_point_v<type>,                                           \
              #in_process,                                                               \
              description},
inline constexpr RecordField kRecordFields[] = {HIL_RECORD_FIELDS(HIL_RECORD_FIELD_DATA)};
#undef HIL_RECORD_FIELD_DATA

inline constexpr std::size_t kRecordFieldCount = sizeof kRecordFields / sizeof kRecordFields[0];

// The CSV header line without its newline: the columns joined by ','.
#define HIL_RECORD_HEADER_COLUMN(column, ...) "," #column
inline constexpr const char* kTimeseriesHeader = HIL_RECORD_FIELDS(HIL_RECORD_HEADER_COLUMN) + 1;
#undef HIL_RECORD_HEADER_COLUMN

// The line of `column`, or nullptr.
constexpr const RecordField* find_record_field(std::string_view column) {
  for (const RecordField& f : kRecordFields) {
    if (column == f.column) return &f;
  }
  return nullptr;
}

// The 1-based position of `column` in timeseries.csv (gnuplot's `using` numbers), 0 if none.
constexpr std::size_t record_column_number(std::string_view column) {
  for (std::size_t i = 0; i < kRecordFieldCount; ++i) {
    if (column == kRecordFields[i].column) return i + 1;
  }
  return 0;
}

// `column` itself if the table has it. Called in a constant expression (a constexpr variable),
// a name the table lacks does not compile: code naming a column (the report, a figure) breaks at
// build time when the table changes, not at run time.
constexpr const char* record_column(std::string_view column) {
  const RecordField* field = find_record_field(column);
  return field != nullptr ? field->column : throw std::logic_error("no such recorded column");
}

}  // namespace hil::common
