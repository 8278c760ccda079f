#pragma once
// Exponentials built from + - * / only, so results are bit-identical on every
// architecture (libm's exp/pow may round differently on x86_64 and aarch64,
// and a Q-table initialised from them would train differently).

namespace dqp::detmath {

// Natural logarithm for x > 0 via the atanh series after scaling x into [0.5, 2).
inline double log(double x) {
  int exponent = 0;
  while (x >= 2.0) { x *= 0.5; ++exponent; }
  while (x < 0.5) { x *= 2.0; --exponent; }
  const double z = (x - 1.0) / (x + 1.0);
  const double z2 = z * z;
  double term = z;
  double sum = 0.0;
  for (int k = 0; k < 60; ++k) {
    sum += term / (2 * k + 1);
    term *= z2;
  }
  constexpr double kLn2 = 0.69314718055994530942;
  return 2.0 * sum + exponent * kLn2;
}

// e^y by halving y until it is small, a Taylor series, then squaring back.
inline double exp(double y) {
  if (y < -700.0) return 0.0;
  int halvings = 0;
  while (y > 0.5 || y < -0.5) { y *= 0.5; ++halvings; }
  double term = 1.0;
  double sum = 1.0;
  for (int k = 1; k < 20; ++k) {
    term *= y / k;
    sum += term;
  }
  for (int i = 0; i < halvings; ++i) sum *= sum;
  return sum;
}

// base^x for base > 0.
inline double pow(double base, double x) { return exp(x * log(base)); }

}  // namespace dqp::detmath
