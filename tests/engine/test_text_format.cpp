// TextBuffer's number conversions (engine/src/text_format.cpp) against printf, the specification they claim:
// "%.*f" at 0..19 decimals and "%.9g", over random values of every magnitude, exact binary ties, carries across a
// power of ten, subnormals, signed zeros, the largest values and non-finite ones; every six-digit fraction and the
// digit patterns that would break the fixed-point digit writer; "%0*lld"; TextBuffer::Row against the checked calls.
#include "text_format.hpp"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cinttypes>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace slvnav::engine {
namespace {

std::uint64_t kPow10Test(int k) {
  std::uint64_t p = 1;
  while (k-- > 0) p *= 10;
  return p;
}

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

TEST(TextFormat, GeneralNineRoundsLargeValuesAndTheirTiesAsPrintf) {
  // From 1e9 on "%.9g" keeps nine digits of an integer part: exact ties (a nine-digit lead, then 5 and zeros, exact
  // in binary up to 2^53 and beyond where the zeros are powers of two) go to the even lead; their neighbours not.
  int mismatches = 0;
  for (int k = 9; k <= 18; ++k) {
    const double unit = std::pow(10.0, k - 8);
    for (const double lead : {100000000.0, 123456788.0, 123456789.0, 999999998.0, 999999999.0}) {
      const double tie = lead * unit + unit / 2;
      for (const double v : {tie, std::nextafter(tie, 0.0), std::nextafter(tie, 1e300), lead * unit, -tie}) {
        const std::string want = printf_general9(v);
        const std::string got = ours_general9(v);
        if (got != want && ++mismatches <= 10) ADD_FAILURE() << "%.9g of " << v << ": " << got << " instead of " << want;
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(TextFormat, NonFiniteValuesAreSpelledAsPrintfSpellsThem) {
  for (const double v : {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_EQ(ours_fixed(v, 6), printf_fixed(v, 6));
    EXPECT_EQ(ours_general9(v), printf_general9(v));
  }
}

TEST(TextFormat, FixedWritesEveryFractionOfSixDigitsAndNineDigitPatterns) {
  // Every fraction at 6 decimals (the output files' precision) behind integer parts of one to six digits, a quarter
  // of a unit away from any tie so that the rounding is not what is tested here but the digits.
  int mismatches = 0;
  auto check = [&](double v, int d) {
    const std::string want = printf_fixed(v, d);
    const std::string got = ours_fixed(v, d);
    if (got != want && ++mismatches <= 10) ADD_FAILURE() << "%." << d << "f of " << v << ": " << got << " instead of " << want;
  };
  const double wholes[] = {0.0, 7.0, 42.0, 365.0, 8191.0, 123456.0};
  for (int k = 0; k < 1000000; ++k) check(wholes[k % 6] + (k + 0.25) * 1e-6, 6);
  // The digit writer makes the digits of a block of up to nine from one product in 57-bit fixed point: the values
  // whose digits it could get wrong are those where the fraction is at its largest (trailing nines) or exactly a
  // multiple of the block's scale (trailing zeros), in every block length, at 9 decimals and as integer parts.
  for (int k = 1; k <= 9; ++k) {
    const std::uint64_t top = kPow10Test(k), scale = k >= 2 ? kPow10Test(k - 2) : 1;
    const double unit = 1.0 / static_cast<double>(top);
    for (std::uint64_t lead = 0; lead < 100; ++lead) {
      for (const std::uint64_t x : {lead * scale, lead * scale + scale - 1, top - 1 - lead}) {
        if (x >= top) continue;
        const double xd = static_cast<double>(x);
        check(xd + 0.25, 0);                 // k digits before the point
        check(xd + 0.5, 0);                  // an exact tie: the even neighbour
        check((xd + 0.25) * unit, k);        // k digits after it
        check(3.0 + (xd + 0.25) * unit, k);
        check((xd + 0.25) * 1e-9, 9);        // a nine-digit block with leading zeros
      }
    }
  }
  std::mt19937_64 rng(11);
  for (int i = 0; i < 300000; ++i) check(static_cast<double>(rng() % 1000000000) * 1e-9 + static_cast<double>(rng() % 100), 9);
  EXPECT_EQ(mismatches, 0);
}

TEST(TextFormat, ZeroPaddedIsPrintf) {
  std::vector<std::int64_t> values = {0, 1, -1, 9, 10, 999999999, 1000000000, -999999999, INT64_MAX, INT64_MIN,
                                      INT64_MIN + 1};
  std::mt19937_64 rng(12);
  for (int i = 0; i < 20000; ++i) {
    const std::int64_t v = static_cast<std::int64_t>(rng() >> (rng() % 64));
    values.push_back(i % 2 == 0 ? v : -v);
  }
  int mismatches = 0;
  for (const std::int64_t v : values) {
    for (const int width : {0, 1, 2, 9, 10, 19, 20, 25}) {
      char want[64];
      std::snprintf(want, sizeof want, "%0*" PRId64, width, v);
      TextBuffer b;
      b.zero_padded(v, width);
      if (b.str() != want && ++mismatches <= 10)
        ADD_FAILURE() << "%0" << width << "lld of " << v << ": " << b.str() << " instead of " << want;
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(TextFormat, RowWritesWhatTheCheckedCallsWrite) {
  // Rows of every piece, one after another in one buffer (as the per-sample files build them), against the same
  // pieces through TextBuffer's checked calls; a number far longer than a row's usual ones (1e300 in fixed
  // notation, to_chars' path) included.
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> uniform(-50.0, 50.0);
  TextBuffer rows, checked;
  for (int i = 0; i < 2000; ++i) {
    const double x = uniform(rng), y = i == 1000 ? 1e300 : uniform(rng) * 1e-7;
    const std::int64_t t = static_cast<std::int64_t>(rng() >> 8) - (1LL << 54);
    {
      TextBuffer::Row r = rows.row(6, 4 + 5);
      r.integer(t).put(',').fixed(x, 6).put(',').fixed(y, 9).put(' ').general9(x).put(',').general9(y).put("text");
      r.zero_padded(t % 1000000000, 9).put('\n');
    }
    checked.integer(t).put(',').fixed(x, 6).put(',').fixed(y, 9).put(' ').general9(x).put(',').general9(y).put("text");
    checked.zero_padded(t % 1000000000, 9).put('\n');
    ASSERT_EQ(rows.size(), checked.size()) << "row " << i;
  }
  EXPECT_EQ(rows.str(), checked.str());
}

TEST(TextFormatDeathTest, RowLongerThanDeclaredAborts) {
  EXPECT_DEATH(
      {
        TextBuffer b;
        TextBuffer::Row r = b.row(0, 3);
        r.put("four");
      },
      "longer than its declared size");
}

}  // namespace
}  // namespace slvnav::engine
