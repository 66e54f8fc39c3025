// Regularized incomplete gamma by its power series (x < a + 1) or its continued
// fraction, evaluated by the modified Lentz method (Abramowitz & Stegun 6.5.29 and
// 6.5.31); the quantile by bisection on the CDF, which is monotonic.
#include "core/chi_square.h"

#include <cassert>
#include <cmath>

namespace imucal {
namespace {

constexpr double kEpsilon = 1e-15;
constexpr int kMaxIterations = 100000;

// P(a, x), x >= 0, a > 0.
double LowerRegularizedGamma(double a, double x) {
  if (x <= 0) return 0;
  // lgamma_r, not std::lgamma: glibc's lgamma writes the global signgam, a data
  // race when Allan curves are analysed on several threads at once.
  int sign = 0;
  const double log_prefactor = a * std::log(x) - x - ::lgamma_r(a, &sign);
  if (x < a + 1) {
    // P = x^a e^-x / Γ(a+1) · Σ x^n / ((a+1)…(a+n))
    double term = 1 / a, sum = term;
    for (int n = 1; n < kMaxIterations && std::abs(term) > kEpsilon * std::abs(sum); ++n) {
      term *= x / (a + n);
      sum += term;
    }
    return sum * std::exp(log_prefactor);
  }
  // Q = e^-x x^a / Γ(a) · 1/(x+1-a- 1·(1-a)/(x+3-a- 2·(2-a)/(x+5-a- …)))
  constexpr double kTiny = 1e-300;
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int n = 1; n < kMaxIterations; ++n) {
    const double an = -n * (n - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < kEpsilon) break;
  }
  return 1 - std::exp(log_prefactor) * h;
}

}  // namespace

double ChiSquareCdf(double x, double dof) {
  assert(dof > 0);
  return LowerRegularizedGamma(dof / 2, x / 2);
}

double ChiSquareQuantile(double p, double dof) {
  assert(p > 0 && p < 1 && dof > 0);
  double low = 0, high = dof + 10 * std::sqrt(2 * dof) + 10;
  while (ChiSquareCdf(high, dof) < p) high *= 2;
  while (high - low > 1e-12 * high) {
    const double mid = (low + high) / 2;
    (ChiSquareCdf(mid, dof) < p ? low : high) = mid;
  }
  return (low + high) / 2;
}

}  // namespace imucal
