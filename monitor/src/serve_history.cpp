// The dashboard's bounded, decimated history of the loop (serve.hpp).
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <type_traits>

#include <spdlog/fmt/fmt.h>

#include "hil/monitor/serve.hpp"

namespace hil::monitor::serve {

SeriesHistory::SeriesHistory(double history_s, double rate_hz)
    : history_s_(history_s), rate_hz_(rate_hz) {
  if (!(history_s > 0 && history_s <= 3600)) {
    throw std::invalid_argument("history must be in (0, 3600] s");
  }
  if (!(rate_hz >= 1 && rate_hz <= 1000)) {
    throw std::invalid_argument("display rate must be in [1, 1000] points/s");
  }
}

void SeriesHistory::clear() {
  points_.clear();
  ++epoch_;
  any_ = false;
}

SeriesHistory::Added SeriesHistory::add(const LoopSample& sample) {
  Added result = Added::kKept;
  if (any_ && sample.step <= newest_step_) {
    clear();
    result = Added::kNewRun;
  }
  const bool first = !any_;
  any_ = true;
  newest_step_ = sample.step;
  // The 0.999 keeps a point every 20th step at 1 kHz and 50/s although t = step * dt is not exact
  // in binary.
  if (!first && sample.t_s - last_kept_t_ < 0.999 / rate_hz_) return Added::kSkipped;
  last_kept_t_ = sample.t_s;
  points_.push_back(Point{next_seq_++, sample});
  while (!points_.empty() && points_.front().sample.t_s < sample.t_s - history_s_) {
    points_.pop_front();
  }
  return result;
}

namespace {

// One column: `name` followed by the values of `get` for the points in [begin, end).
template <class It, class Get>
void column(fmt::memory_buffer& out, const char* name, It begin, It end, Get get, bool last) {
  fmt::format_to(std::back_inserter(out), "\"{}\":[", name);
  for (It it = begin; it != end; ++it) {
    if (it != begin) out.push_back(',');
    const auto value = get(*it);
    if constexpr (std::is_floating_point_v<decltype(value)>) {
      // JSON has no NaN or infinity; a non-finite value (a diverged run) is sent as null.
      if (std::isfinite(value)) {
        fmt::format_to(std::back_inserter(out), "{:.7g}", value);
      } else {
        fmt::format_to(std::back_inserter(out), "null");
      }
    } else {
      fmt::format_to(std::back_inserter(out), "{}", value);
    }
  }
  out.push_back(']');
  if (!last) out.push_back(',');
}

}  // namespace

std::string SeriesHistory::json_since(std::uint64_t since, std::uint64_t client_epoch) const {
  const std::uint64_t front = points_.empty() ? next_seq_ : points_.front().seq;
  const bool reset = client_epoch != epoch_ || since < front || since > next_seq_;
  auto begin = points_.begin();
  if (!reset) begin += static_cast<std::ptrdiff_t>(since - front);
  const auto end = points_.end();
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out),
                 "{{\"epoch\":{},\"reset\":{},\"from\":{},\"next\":{},\"count\":{},\"columns\":{{",
                 epoch_, reset ? "true" : "false", reset ? front : since, next_seq_,
                 std::distance(begin, end));
  using P = Point;
  column(
      out, "seq", begin, end, [](const P& p) { return p.seq; }, false);
  column(
      out, "step", begin, end, [](const P& p) { return p.sample.step; }, false);
  column(
      out, "t_s", begin, end, [](const P& p) { return p.sample.t_s; }, false);
  column(
      out, "gamma_d_rad", begin, end, [](const P& p) { return p.sample.gamma_d_rad; }, false);
  column(
      out, "gamma_rad", begin, end, [](const P& p) { return p.sample.gamma_rad; }, false);
  column(
      out, "e_rad", begin, end,
      [](const P& p) { return p.sample.gamma_rad - p.sample.gamma_d_rad; }, false);
  column(
      out, "theta_rad", begin, end, [](const P& p) { return p.sample.theta_rad; }, false);
  column(
      out, "q_radps", begin, end, [](const P& p) { return p.sample.q_radps; }, false);
  column(
      out, "alpha_rad", begin, end, [](const P& p) { return p.sample.alpha_rad; }, false);
  column(
      out, "u_rad", begin, end, [](const P& p) { return p.sample.u_rad; }, false);
  column(
      out, "delta_rad", begin, end, [](const P& p) { return p.sample.delta_rad; }, false);
  column(
      out, "zeta", begin, end, [](const P& p) { return p.sample.zeta; }, false);
  column(
      out, "nussbaum", begin, end, [](const P& p) { return p.sample.nussbaum; }, false);
  column(
      out, "delta_hat1", begin, end, [](const P& p) { return p.sample.delta_hat1; }, false);
  column(
      out, "delta_hat2", begin, end, [](const P& p) { return p.sample.delta_hat2; }, false);
  column(
      out, "delta_hat3", begin, end, [](const P& p) { return p.sample.delta_hat3; }, false);
  column(
      out, "w1_norm", begin, end, [](const P& p) { return p.sample.w1_norm; }, false);
  column(
      out, "w2_norm", begin, end, [](const P& p) { return p.sample.w2_norm; }, false);
  column(
      out, "w3_norm", begin, end, [](const P& p) { return p.sample.w3_norm; }, false);
  column(
      out, "actuator_status", begin, end, [](const P& p) { return p.sample.actuator_status; },
      true);
  out.append(std::string_view("}}"));
  return fmt::to_string(out);
}

}  // namespace hil::monitor::serve
