#include "hil/recorder/run_record.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <type_traits>

#include "hil/actuator/stages.hpp"

namespace hil::common {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

void append_value(std::string& line, double value) {
  char buffer[32];
  // Shortest text that reads back to the same double: bit-exact comparison of runs by text.
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  line.append(buffer, result.ptr);
}

template <class Integer>
void append_value(std::string& line, Integer value) {
  static_assert(std::is_integral_v<Integer>, "a recorded quantity is a double or an integer");
  char buffer[24];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  line.append(buffer, result.ptr);
}

// The figure script with each "{column}" replaced by its gnuplot column number (the position in
// timeseries.csv, from the table), so the figures follow the table if a column is added.
std::string with_column_numbers(const std::string& text) {
  std::string out;
  std::size_t at = 0;
  while (true) {
    const std::size_t open = text.find('{', at);
    if (open == std::string::npos) break;
    const std::size_t close = text.find('}', open);
    const std::string name =
        close == std::string::npos ? text.substr(open) : text.substr(open + 1, close - open - 1);
    const std::size_t number = close == std::string::npos ? 0 : record_column_number(name);
    if (number == 0) {
      throw std::logic_error("figures.gp: no column '" + name + "' in record_fields.hpp");
    }
    out.append(text, at, open - at);
    out += std::to_string(number);
    at = close + 1;
  }
  return out.append(text, at, std::string::npos);
}

}  // namespace

const char* timeseries_header() {
  return kTimeseriesHeader;
}

void format_timeseries_row(const StepRecord& r, std::string& line) {
  line.clear();
  // Every column followed by ','; the last ',' becomes the row's newline.
#define HIL_APPEND_COLUMN(column, ...) \
  append_value(line, r.column);        \
  line.push_back(',');
  HIL_RECORD_FIELDS(HIL_APPEND_COLUMN)
#undef HIL_APPEND_COLUMN
  line.back() = '\n';
}

TimeSeriesWriter::TimeSeriesWriter(const std::string& path) : file_(std::fopen(path.c_str(), "w")) {
  if (file_ == nullptr) {
    throw std::runtime_error(path + ": cannot open for writing");
  }
  static char buffer[1 << 16];
  std::setvbuf(file_, buffer, _IOFBF, sizeof buffer);
  std::fputs(timeseries_header(), file_);
  std::fputc('\n', file_);
}

TimeSeriesWriter::~TimeSeriesWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void TimeSeriesWriter::write(const StepRecord& record) {
  format_timeseries_row(record, line_);
  std::fwrite(line_.data(), 1, line_.size(), file_);
}

void TimeSeriesWriter::flush() {
  std::fflush(file_);
}

MetricsAccumulator::MetricsAccumulator(const Scenario& scenario)
    : dt_s_(scenario.run.dt_s),
      eval_start_s_(scenario.run.eval_start_s),
      eval_end_s_(scenario.run.eval_end_s),
      scenario_name_(scenario.name),
      law_(scenario.law) {}

void MetricsAccumulator::add(const StepRecord& r) {
  ++steps_;
  last_t_s_ = r.t_s;
  u_max_ = std::max(u_max_, std::fabs(r.u_rad));
  delta_max_ = std::max(delta_max_, std::fabs(r.delta_rad));
  if (have_previous_) {
    const double change = std::fabs(r.delta_rad - previous_delta_);
    delta_rate_max_ = std::max(delta_rate_max_, change / dt_s_);
  }
  zeta_max_ = std::max(zeta_max_, r.zeta);
  if (r.guard_flags != 0u) ++guard_steps_total_;
  zeta_last_ = r.zeta;
  const bool in_window = r.t_s >= eval_start_s_ - 1e-12 && r.t_s <= eval_end_s_ + 1e-12;
  if (in_window) {
    const double e = r.gamma_rad - r.gamma_d_rad;
    ++window_steps_;
    sum_e2_ += e * e;
    max_e_ = std::max(max_e_, std::fabs(e));
    sum_u2_ += r.u_rad * r.u_rad;
    if (have_previous_) delta_variation_ += std::fabs(r.delta_rad - previous_delta_);
    if (r.guard_flags != 0u) ++guard_steps_;
    if ((r.actuator_status & actuator::kInDeadBand) != 0u) ++dead_band_steps_;
    if ((r.actuator_status & actuator::kBacklashHolding) != 0u) ++backlash_hold_steps_;
    if ((r.actuator_status & actuator::kSaturated) != 0u) ++saturated_steps_;
    if ((r.actuator_status & actuator::kRateLimited) != 0u) ++rate_limited_steps_;
  }
  previous_delta_ = r.delta_rad;
  have_previous_ = true;
}

nlohmann::json MetricsAccumulator::finish(double wall_time_s, bool complete,
                                          const std::string& end_reason,
                                          std::uint64_t overruns) const {
  const double n = static_cast<double>(window_steps_);
  const double sim_time_s = static_cast<double>(steps_) * dt_s_;
  auto fraction = [&](std::uint64_t count) {
    return window_steps_ == 0 ? 0.0 : static_cast<double>(count) / n;
  };
  nlohmann::json m;
  m["scenario"] = scenario_name_;
  m["law"] = law_;
  m["complete"] = complete;
  m["end_reason"] = end_reason;
  m["steps"] = steps_;
  m["dt_s"] = dt_s_;
  m["sim_time_s"] = sim_time_s;
  m["wall_time_s"] = wall_time_s;
  m["real_time_factor"] = wall_time_s > 0 ? sim_time_s / wall_time_s : 0.0;
  m["overruns"] = overruns;
  m["eval_window_s"] = {eval_start_s_, eval_end_s_};
  m["eval_steps"] = window_steps_;
  if (window_steps_ > 0) {
    m["tracking_rms_deg"] = std::sqrt(sum_e2_ / n) * kDegPerRad;
    m["tracking_max_deg"] = max_e_ * kDegPerRad;
    m["u_rms_deg"] = std::sqrt(sum_u2_ / n) * kDegPerRad;
  } else {
    m["tracking_rms_deg"] = nullptr;  // the run ended before the window
    m["tracking_max_deg"] = nullptr;
    m["u_rms_deg"] = nullptr;
  }
  m["u_max_abs"] = u_max_;
  m["u_max_abs_deg"] = u_max_ * kDegPerRad;
  m["delta_max_abs"] = delta_max_;
  m["delta_max_abs_deg"] = delta_max_ * kDegPerRad;
  m["delta_rate_max_degps"] = delta_rate_max_ * kDegPerRad;
  m["delta_total_variation_deg"] = delta_variation_ * kDegPerRad;
  m["zeta_max"] = zeta_max_;
  m["zeta_final"] = zeta_last_;
  m["guard_steps"] = guard_steps_;
  m["guard_steps_total"] = guard_steps_total_;
  m["dead_band_fraction"] = fraction(dead_band_steps_);
  m["backlash_hold_fraction"] = fraction(backlash_hold_steps_);
  m["saturated_fraction"] = fraction(saturated_steps_);
  m["rate_limited_fraction"] = fraction(rate_limited_steps_);
  return m;
}

void write_file_atomic(const std::string& path, const std::string& text) {
  // A temporary name of this write's own (mkstemp), so two writers of one path never share it: each
  // rename installs a whole file, the last one wins.
  std::string temp = path + ".tmp.XXXXXX";
  const int fd = ::mkstemp(temp.data());
  if (fd < 0) throw std::runtime_error(path + ".tmp: cannot create: " + std::strerror(errno));
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(temp.c_str());
      throw std::runtime_error(temp + ": write failed: " + why);
    }
    written += static_cast<std::size_t>(n);
  }
  ::fchmod(fd, 0644);  // mkstemp makes 0600; the run folder's files are readable like before
  if (::close(fd) != 0) {
    ::unlink(temp.c_str());
    throw std::runtime_error(temp + ": close failed: " + std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    ::unlink(temp.c_str());
    throw std::runtime_error(path + ": cannot rename from " + temp + ": " + ec.message());
  }
}

bool write_figures(const std::string& run_dir, const std::string& title, std::string& error) {
  // Column numbers come from the table (record_fields.hpp); the plot shows degrees.
  const std::string script =
      R"(# Figures of a run (regenerate: gnuplot figures.gp in the run folder)
set datafile separator ','
set terminal pngcairo size 1000,700 font 'DejaVu Sans,10' noenhanced
set grid
set key top right
d = 180.0/pi
set xlabel 't [s]'
TITLE = ')" +
      title + with_column_numbers(R"('

set output 'fig1_tracking.png'
set multiplot layout 2,1 title TITLE.': flight-path angle (cf. paper Fig. 1, 4)'
set ylabel 'angle [deg]'
plot 'timeseries.csv' every ::1 using {t_s}:(${gamma_d_rad}*d) with lines lw 2 title 'gamma_d', '' every ::1 using {t_s}:(${gamma_rad}*d) with lines lw 1.5 title 'gamma'
set ylabel 'e1 = gamma - gamma_d [deg]'
plot 'timeseries.csv' every ::1 using {t_s}:(${e1_rad}*d) with lines title 'e1'
unset multiplot

set output 'fig2_theta_q.png'
set multiplot layout 2,1 title TITLE.': pitch angle and pitch rate (cf. paper Fig. 2)'
set ylabel 'theta [deg]'
plot 'timeseries.csv' every ::1 using {t_s}:(${theta_rad}*d) with lines title 'theta', '' every ::1 using {t_s}:(${alpha_rad}*d) with lines title 'alpha'
set ylabel 'q [deg/s]'
plot 'timeseries.csv' every ::1 using {t_s}:(${q_radps}*d) with lines title 'q'
unset multiplot

set output 'fig3_control.png'
set multiplot layout 2,1 title TITLE.': command and actual deflection (cf. paper Fig. 3, 4)'
set ylabel 'u [deg]'
plot 'timeseries.csv' every ::1 using {t_s}:(${u_rad}*d) with lines title 'u (command)'
set ylabel 'delta [deg]'
plot 'timeseries.csv' every ::1 using {t_s}:(${delta_rad}*d) with lines title 'delta (actuator output)'
unset multiplot

set output 'fig5_adaptive.png'
set multiplot layout 3,1 title TITLE.': adaptive estimates (cf. paper Fig. 5)'
set ylabel 'delta_hat_i'
plot 'timeseries.csv' every ::1 using {t_s}:{delta_hat1} with lines title 'delta_hat1', '' every ::1 using {t_s}:{delta_hat2} with lines title 'delta_hat2', '' every ::1 using {t_s}:{delta_hat3} with lines title 'delta_hat3'
set ylabel '||W_hat_i||'
plot 'timeseries.csv' every ::1 using {t_s}:{w1_norm} with lines title '||W1||', '' every ::1 using {t_s}:{w2_norm} with lines title '||W2||', '' every ::1 using {t_s}:{w3_norm} with lines title '||W3||'
set ylabel 'zeta, N(zeta)'
plot 'timeseries.csv' every ::1 using {t_s}:{zeta} with lines title 'zeta', '' every ::1 using {t_s}:{nussbaum} with lines title 'N(zeta)'
unset multiplot
)");
  write_file_atomic(run_dir + "/figures.gp", script);
  const std::string command = "cd '" + run_dir + "' && gnuplot figures.gp > figures.log 2>&1";
  const int status = std::system(command.c_str());
  if (status != 0) {
    error = "gnuplot failed (exit " + std::to_string(status) + "), see " + run_dir + "/figures.log";
    return false;
  }
  return true;
}

}  // namespace hil::common
