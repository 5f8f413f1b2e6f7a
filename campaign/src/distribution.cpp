#include "hil/campaign/distribution.hpp"

#include <cmath>
#include <stdexcept>

#include "hil/common/enum_names.hpp"

namespace hil::campaign {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

const char* kind_name(DistributionKind kind) {
  static constexpr common::EnumName<DistributionKind> kNames[] = {
      {DistributionKind::kUniform, "uniform"},
      {DistributionKind::kNormal, "normal"},
      {DistributionKind::kTruncatedNormal, "truncated_normal"},
      {DistributionKind::kRelative, "relative"}};
  return common::name_of(kind, kNames, "?");
}

std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::mt19937_64 case_generator(std::uint64_t seed, std::uint64_t case_index,
                               std::uint64_t dispersion_index) {
  const std::uint64_t z0 = splitmix64(seed);
  const std::uint64_t z1 = splitmix64(z0 ^ case_index);
  const std::uint64_t z2 = splitmix64(z1 ^ dispersion_index);
  return std::mt19937_64(z2);
}

double unit_uniform(std::mt19937_64& generator) {
  return static_cast<double>(generator() >> 11) * 0x1.0p-53;
}

double normal_cdf(double x) {
  return 0.5 * std::erfc(-x / std::sqrt(2.0));
}

double normal_quantile(double p) {
  if (!(p > 0.0 && p < 1.0)) throw std::invalid_argument("normal_quantile: p outside (0, 1)");
  // Acklam's rational approximation (relative error < 1.2e-9) ...
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  constexpr double kLow = 0.02425;
  double x = 0;
  if (p < kLow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - kLow) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  // ... refined by one Halley step on the erfc-based CDF.
  const double e = normal_cdf(x) - p;
  const double u = e * std::sqrt(2 * kPi) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

double sample(const Distribution& dist, std::mt19937_64& generator) {
  switch (dist.kind) {
    case DistributionKind::kUniform:
      return dist.min + (dist.max - dist.min) * unit_uniform(generator);
    case DistributionKind::kNormal: {
      const double u1 = unit_uniform(generator);
      const double u2 = unit_uniform(generator);
      return dist.mean + dist.sd * std::sqrt(-2 * std::log(1 - u1)) * std::cos(2 * kPi * u2);
    }
    case DistributionKind::kTruncatedNormal: {
      double lo = (dist.min - dist.mean) / dist.sd;
      double hi = (dist.max - dist.mean) / dist.sd;
      const bool mirrored = lo > 0;  // work in the lower tail, where Phi keeps its precision
      if (mirrored) {
        const double t = lo;
        lo = -hi;
        hi = -t;
      }
      const double plo = normal_cdf(lo);
      const double phi = normal_cdf(hi);
      const double u = unit_uniform(generator);
      double p = plo + u * (phi - plo);
      if (!(p > 0.0)) p = plo > 0.0 ? plo : 1e-300;
      if (!(p < 1.0)) p = std::nextafter(1.0, 0.0);
      double z = normal_quantile(p);
      z = std::fmin(std::fmax(z, lo), hi);  // rounding never leaves [min, max]
      if (mirrored) z = -z;
      const double x = dist.mean + dist.sd * z;
      return std::fmin(std::fmax(x, dist.min), dist.max);
    }
    case DistributionKind::kRelative:
      return dist.base * (1 + dist.fraction * (2 * unit_uniform(generator) - 1));
  }
  return 0;
}

}  // namespace hil::campaign
