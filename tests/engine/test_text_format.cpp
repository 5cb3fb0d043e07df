// TextBuffer's number conversions (engine/src/text_format.cpp) against printf, the specification they claim:
// "%.*f" at 0..19 decimals and "%.9g", over random values of every magnitude, exact binary ties, carries across a
// power of ten, subnormals, signed zeros, the largest values and non-finite ones.
#include "text_format.hpp"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace slvnav::engine {
namespace {

std::string printf_fixed(double v, int decimals) {
  std::vector<char> buf(512);
  std::snprintf(buf.data(), buf.size(), "%.*f", decimals, v);
  return buf.data();
}

std::string printf_general9(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string ours_fixed(double v, int decimals) {
  TextBuffer b;
  b.fixed(v, decimals);
  return b.take();
}

std::string ours_general9(double v) {
  TextBuffer b;
  b.general9(v);
  return b.take();
}

// Values of every magnitude and their neighbours, negatives included.
std::vector<double> sample_values() {
  std::vector<double> values;
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> mantissa(1.0, 10.0);
  std::uniform_int_distribution<int> exponent(-25, 25);
  for (int i = 0; i < 200000; ++i) {
    const double v = mantissa(rng) * std::pow(10.0, exponent(rng));
    values.push_back(i % 2 == 0 ? v : -v);
  }
  // Random bit patterns: any finite double.
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (std::isfinite(v)) values.push_back(v);
  }
  // Exact binary ties at some number of decimals: k / 2^n has n decimals, its last digit 5.
  for (int n = 1; n <= 30; ++n) {
    for (int k = 1; k < 200; k += 2) values.push_back(std::ldexp(static_cast<double>(k), -n));
    values.push_back(std::ldexp(3.0, -n) + 1.0);
  }
  // Carries into a new digit, and values next to them.
  for (int p = -12; p <= 18; ++p) {
    const double t = std::pow(10.0, p);
    for (const double f : {0.9999999995, 0.99999999949, 0.999999999951, 0.9999995, 0.99999949999, 1.0, 1.0000000005}) {
      values.push_back(t * f);
      values.push_back(std::nextafter(t * f, 0.0));
      values.push_back(std::nextafter(t * f, 1e300));
    }
  }
  for (const double v : {0.0, -0.0, 1.0, -1.0, 0.5, 1.5, 2.5, -2.5, 0.125, 0.375, 1e-7, 5e-7, 4.9999999e-7, 1e15,
                         9007199254740991.0, 9007199254740993.0, 1.8446744073709552e19, 9.2233720368547758e18,
                         1e22, 1e23, DBL_MAX, -DBL_MAX, DBL_MIN, DBL_TRUE_MIN, -DBL_TRUE_MIN, 1e-300}) {
    values.push_back(v);
  }
  return values;
}

TEST(TextFormat, FixedIsPrintfAtEveryPrecision) {
  const std::vector<double> values = sample_values();
  int mismatches = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    for (const int d : {0, 1, 2, 3, 6, 9, 12, 15, 17, 19}) {
      if (i % 7 != 0 && d != 6 && d != 9) continue;  // the output files' precisions for every value
      const std::string want = printf_fixed(values[i], d);
      const std::string got = ours_fixed(values[i], d);
      if (got != want && ++mismatches <= 10) ADD_FAILURE() << "%." << d << "f of " << values[i] << ": " << got
                                                           << " instead of " << want;
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(TextFormat, GeneralNineIsPrintf) {
  const std::vector<double> values = sample_values();
  int mismatches = 0;
  for (const double v : values) {
    const std::string want = printf_general9(v);
    const std::string got = ours_general9(v);
    if (got != want && ++mismatches <= 10) ADD_FAILURE() << "%.9g of " << v << ": " << got << " instead of " << want;
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(TextFormat, TiesGoToTheEvenDigitAsPrintfDoes) {
  // The exact binary ties: printf (and these conversions) round half to even.
  EXPECT_EQ(ours_fixed(0.5, 0), "0");
  EXPECT_EQ(ours_fixed(1.5, 0), "2");
  EXPECT_EQ(ours_fixed(2.5, 0), "2");
  EXPECT_EQ(ours_fixed(0.125, 2), "0.12");
  EXPECT_EQ(ours_fixed(0.375, 2), "0.38");
  EXPECT_EQ(ours_fixed(0.0078125, 6), "0.007812");  // 2^-7
  EXPECT_EQ(ours_fixed(-0.0000005, 6), printf_fixed(-0.0000005, 6));
  EXPECT_EQ(ours_fixed(-1e-9, 6), "-0.000000");  // the sign of a negative value that rounds to zero stays
  EXPECT_EQ(ours_fixed(-0.0, 3), "-0.000");
  EXPECT_EQ(ours_general9(0.000123456789), "0.000123456789");
  EXPECT_EQ(ours_general9(9.9999999996), "10");
  EXPECT_EQ(ours_general9(999999999.6), "1e+09");
  EXPECT_EQ(ours_general9(-0.0), "-0");
}

TEST(TextFormat, NonFiniteValuesAreSpelledAsPrintfSpellsThem) {
  for (const double v : {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_EQ(ours_fixed(v, 6), printf_fixed(v, 6));
    EXPECT_EQ(ours_general9(v), printf_general9(v));
  }
}

}  // namespace
}  // namespace slvnav::engine
