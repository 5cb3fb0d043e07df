// The number conversions of TextBuffer (text_format.hpp): exact decimal rounding in integer arithmetic for the
// values the output files hold, std::to_chars for everything else. Callers: TextBuffer and TextBuffer::Row only.
//
// A finite double is m 2^e with an integer m < 2^53. Its value times 10^d is then the integer N = m 10^d shifted by
// e, and printf's "%.{d}f" digits are N 2^e rounded to the nearest integer, ties to even (glibc and libstdc++ both
// round the exact binary value that way). With d <= 19 and m < 2^53, N < 2^117 fits an unsigned 128-bit integer, so
// the rounding is exact: the integer part of the shifted N, the discarded bits against one half. Most numbers need
// not even that: the product in double rounds the same where it is far from a tie (scaled_round). The digits are
// then written in place, nine at a time from one product in fixed point (put_digits9). "%.6f" and "%.9f" cost about
// 97 instructions a number on the paper's five-method run (callgrind: 71.4 M for its 738 460 numbers; 161 with
// the digits written to a buffer and copied, about 610 for to_chars with a precision, its general printf
// algorithm), "%.9g" about 146 (21.4 M for 146 769; 311 before).
#include "text_format.hpp"

#include <cstring>

namespace slvnav::engine {
namespace {

__extension__ typedef unsigned __int128 u128;  // GCC and Clang on 64-bit targets

constexpr std::uint64_t kPow10[20] = {1ULL,
                                      10ULL,
                                      100ULL,
                                      1000ULL,
                                      10000ULL,
                                      100000ULL,
                                      1000000ULL,
                                      10000000ULL,
                                      100000000ULL,
                                      1000000000ULL,
                                      10000000000ULL,
                                      100000000000ULL,
                                      1000000000000ULL,
                                      10000000000000ULL,
                                      100000000000000ULL,
                                      1000000000000000ULL,
                                      10000000000000000ULL,
                                      100000000000000000ULL,
                                      1000000000000000000ULL,
                                      10000000000000000000ULL};

// The conversions are inlined into each caller below, some with constant decimals.
#define SLVNAV_ALWAYS_INLINE inline __attribute__((always_inline))

/// |v| 10^d rounded exactly (ties to even) into q, for finite v, in 128-bit integer arithmetic: scaled_round's
/// path for ties, near-ties and large products (a few in a thousand of the output files' numbers), kept out of line
/// so that the common path needs no saved registers. False when the result may not fit 64 bits.
__attribute__((noinline)) bool scaled_round_exact(double a, int d, std::uint64_t& q) {
  std::uint64_t bits;
  std::memcpy(&bits, &a, sizeof bits);
  const int biased = static_cast<int>(bits >> 52);  // a >= 0: no sign bit
  std::uint64_t m = bits & ((1ULL << 52) - 1);
  int e;
  if (biased == 0) {
    e = -1074;  // subnormal (or zero)
  } else {
    m |= 1ULL << 52;
    e = biased - 1075;
  }
  const u128 n = static_cast<u128>(m) * kPow10[d];
  if (e >= 0) {
    // An integer: exact when it fits 64 bits (m 10^d < 2^117, so any e >= 11 may not).
    if (e > 10 || (n >> (64 - e)) != 0) return false;
    q = static_cast<std::uint64_t>(n << e);
    return true;
  }
  const int k = -e;
  if (k >= 118) {  // n < 2^117 <= half of 2^k: rounds to zero
    q = 0;
    return true;
  }
  const u128 whole = n >> k;
  if ((whole >> 63) != 0) return false;  // leave room for the rounding carry
  const u128 rest = n - (whole << k);
  const u128 half = static_cast<u128>(1) << (k - 1);
  q = static_cast<std::uint64_t>(whole);
  if (rest > half || (rest == half && (q & 1) != 0)) ++q;
  return true;
}

/// |v| 10^d rounded to the nearest integer (ties to even) into q, with d in 0..19. False when v is not finite or
/// the result may not fit 64 bits (then the caller falls back to to_chars).
SLVNAV_ALWAYS_INLINE bool scaled_round(double v, int d, std::uint64_t& q) {
  // First in double: y = |v| 10^d rounded is within ulp(y) / 2 of the exact product, so when y's fractional part is
  // farther than that from one half, y's rounding is the exact one (u = y 2^-52 bounds ulp(y) from above; twice
  // that as margin). Ties and near-ties, and y >= 2^50 (also inf and NaN, which fail the comparison), take the
  // integer path.
  static constexpr double kPow10Double[20] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,
                                              1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19};
  const double a = std::abs(v);
  const double y = a * kPow10Double[d];  // 10^d is exact in double up to 10^22
  if (y < 0x1p50) {
    const std::int64_t whole = static_cast<std::int64_t>(y);  // floor: y >= 0
    const double r = y - static_cast<double>(whole);           // exact (whole and y differ by less than one)
    const double margin = y * 0x1p-51;
    if (r > 0.5 + margin) {
      q = static_cast<std::uint64_t>(whole) + 1;
      return true;
    }
    if (r < 0.5 - margin) {
      q = static_cast<std::uint64_t>(whole);
      return true;
    }
  }
  return std::isfinite(a) && scaled_round_exact(a, d, q);
}

/// a 10^-k rounded to the nearest integer (ties to even) into q, for 1 <= k <= 19 and 1 <= a < 2^64: "%.9g"'s
/// nine digits of a value from 1e9 on. a = m 2^e exactly, so q is m 2^e over 10^k rounded in 64-bit integers: the
/// integer m 2^e divided by 10^k (e >= 0), or m divided by 10^k 2^-e (e < 0). False when that divisor would not fit
/// 64 bits (values below 1e9 are not asked for).
bool scaled_down_round(double a, int k, std::uint64_t& q) {
  std::uint64_t bits;
  std::memcpy(&bits, &a, sizeof bits);
  const std::uint64_t m = (bits & ((1ULL << 52) - 1)) | (1ULL << 52);  // a >= 1 is normal
  const int e = static_cast<int>(bits >> 52) - 1075;
  std::uint64_t numerator, divisor;
  if (e >= 0) {
    numerator = m << e;  // a < 2^64: m 2^e fits
    divisor = kPow10[k];
  } else {
    if (-e > 63 || kPow10[k] > (~0ULL >> -e)) return false;
    numerator = m;
    divisor = kPow10[k] << -e;
  }
  q = numerator / divisor;
  const std::uint64_t rest = numerator - q * divisor;
  // rest against half the divisor without doubling it (2 rest may not fit 64 bits)
  if (rest > divisor - rest || (rest == divisor - rest && (q & 1) != 0)) ++q;
  return true;
}

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/// Writes the k decimal digits of x < 10^k (leading zeros included, 1 <= k <= 9) at `out`, left to right; returns
/// the end. With m = k - 1 (k odd) or k - 2 (k even) digits after the leading one or two, t = x ceil(2^57 / 10^m)
/// holds x / 10^m above bit 57 and the remaining digits as a binary fraction below it, each pair of which one
/// multiplication by 100 lifts above bit 57. Exact: the ceiling's excess adds less than x 2^-57 < 10^k 2^-57 <= 10^-m
/// to the fraction (10^(k+m) <= 10^17 < 2^57), less than the gap to the next multiple of 10^-m, and every product
/// stays below 100 2^57 + 10^9 < 2^64. (Also checked once against division for every x of every k: 1.1e9 values.)
constexpr int kFractionBits = 57;
constexpr std::uint64_t ceil_pow2_57_over(std::uint64_t p) { return ((1ULL << kFractionBits) + p - 1) / p; }
constexpr std::uint64_t kDigitMagic[9] = {ceil_pow2_57_over(kPow10[0]), ceil_pow2_57_over(kPow10[1]),
                                          ceil_pow2_57_over(kPow10[2]), ceil_pow2_57_over(kPow10[3]),
                                          ceil_pow2_57_over(kPow10[4]), ceil_pow2_57_over(kPow10[5]),
                                          ceil_pow2_57_over(kPow10[6]), ceil_pow2_57_over(kPow10[7]),
                                          ceil_pow2_57_over(kPow10[8])};

SLVNAV_ALWAYS_INLINE char* put_digits9(char* out, std::uint32_t x, int k) {
  constexpr std::uint64_t kMask = (1ULL << kFractionBits) - 1;
  const int m = k - 2 + (k & 1);
  std::uint64_t t = x * kDigitMagic[m];
  if (k & 1) {
    *out++ = static_cast<char>('0' + (t >> kFractionBits));
  } else {
    std::memcpy(out, kDigitPairs + 2 * (t >> kFractionBits), 2);
    out += 2;
  }
#pragma GCC unroll 4
  for (int left = m; left > 0; left -= 2) {
    t = (t & kMask) * 100;
    std::memcpy(out, kDigitPairs + 2 * (t >> kFractionBits), 2);
    out += 2;
  }
  return out;
}

/// The k decimal digits of x < 10^k (1 <= k <= 20) at `out`: in blocks of nine, the first one shorter.
SLVNAV_ALWAYS_INLINE char* put_digits(char* out, std::uint64_t x, int k) {
  if (k > 18) {
    const std::uint64_t high = x / kPow10[18];
    out = put_digits9(out, static_cast<std::uint32_t>(high), k - 18);
    x -= high * kPow10[18];
    k = 18;
  }
  if (k > 9) {
    const std::uint64_t high = x / kPow10[9];
    out = put_digits9(out, static_cast<std::uint32_t>(high), k - 9);
    x -= high * kPow10[9];
    k = 9;
  }
  return put_digits9(out, static_cast<std::uint32_t>(x), k);
}

/// The number of decimal digits of x (1..20).
SLVNAV_ALWAYS_INLINE int digit_count(std::uint64_t x) {
  int n = 1;
  while (n < 20 && x >= kPow10[n]) ++n;
  return n;
}

/// Writes q as the decimal with d digits after the point ("%.{d}f" of q 10^-d, at least one digit before the
/// point: "0.000123") straight into `out` (room for 40 characters: 20 digits, the point, 19 decimals); returns the
/// end.
SLVNAV_ALWAYS_INLINE char* put_scaled(char* out, std::uint64_t q, int d) {
  const std::uint64_t whole = q / kPow10[d];
  if (whole < 10) *out++ = static_cast<char>('0' + whole);  // most of the output files' numbers
  else out = put_digits(out, whole, digit_count(whole));
  if (d == 0) return out;
  *out++ = '.';
  return put_digits(out, q - whole * kPow10[d], d);
}

/// "%.*f" by to_chars (specified as printf's): values scaled_round leaves, any precision.
__attribute__((noinline)) char* fixed_by_to_chars(char* out, char* end, double v, int decimals) {
  const std::to_chars_result r = std::to_chars(out, end, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) throw std::length_error("TextBuffer: a number did not fit its conversion buffer");
  return r.ptr;
}

/// format_fixed for 0 <= d <= 19. Instantiated apart for the output files' precisions (6 and 9 decimals), where
/// every 10^d is a constant and the divisions by it become multiplications, each in its own function so that it
/// needs no saved registers (format_fixed jumps to it).
SLVNAV_ALWAYS_INLINE char* fixed_at(char* out, char* end, double v, int d) {
  std::uint64_t q;
  if (end - out >= 48 && scaled_round(v, d, q)) {
    if (std::signbit(v)) *out++ = '-';  // printf keeps the sign of a negative value that rounds to zero
    return put_scaled(out, q, d);
  }
  return fixed_by_to_chars(out, end, v, d);
}

template <int D>
__attribute__((noinline)) char* fixed_const(char* out, char* end, double v) {
  return fixed_at(out, end, v, D);
}

/// Any other precision.
__attribute__((noinline)) char* fixed_any(char* out, char* end, double v, int decimals) {
  if (decimals >= 0 && decimals <= 19) return fixed_at(out, end, v, decimals);
  return fixed_by_to_chars(out, end, v, decimals);
}

}  // namespace

char* format_fixed(char* out, char* end, double v, int decimals) {
  switch (decimals) {
    case 6:  // the output files' seconds, degrees and metres
      return fixed_const<6>(out, end, v);
    case 9:  // their quaternions
      return fixed_const<9>(out, end, v);
    default:
      return fixed_any(out, end, v, decimals);
  }
}

char* format_zero_padded(char* out, std::int64_t v, int width) {
  if (width == 9 && v >= 0 && v < static_cast<std::int64_t>(kPow10[9]))  // the TUM file's nanoseconds
    return put_digits9(out, static_cast<std::uint32_t>(v), 9);
  if (v < 0) {
    *out++ = '-';
    --width;  // the sign counts in the width
  }
  const std::uint64_t magnitude = v < 0 ? 0 - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v);
  const int n = digit_count(magnitude);
  if (width > n) {
    std::memset(out, '0', static_cast<std::size_t>(width - n));
    out += width - n;
  }
  return put_digits(out, magnitude, n);
}

char* format_general9(char* out, char* end, double v) {
  // "%.9g": with X the decimal exponent of v rounded to 9 significant digits, fixed notation with 8 - X decimals
  // when -4 <= X < 9, exponent notation otherwise; trailing zeros (and a bare point) removed in both.
  const double a = std::abs(v);
  if (a == 0.0) {
    if (std::signbit(v)) *out++ = '-';
    *out++ = '0';
    return out;
  }
  // From 1e-11 on, 8 - X <= 19 decimals hold the nine digits; from 1e19 on, the value is left to to_chars.
  if (a >= 1e-11 && a < 1e19 && end - out >= 48) {  // false for inf and NaN
    // An estimate of X from the binary exponent (X or one less), corrected by the digit count of q:
    // floor(log10(2) (e2 - 1)) for a = f 2^(e2 - 1), 1 <= f < 2 (a is normal here), with 78913 / 2^18 as log10(2)
    // (exact floors for |e2| < 1600; the shift of a negative product rounds down).
    std::uint64_t bits;
    std::memcpy(&bits, &a, sizeof bits);
    const int e2m1 = static_cast<int>(bits >> 52) - 1023;
    int x = (e2m1 * 78913) >> 18;
    for (int tries = 0; tries < 3; ++tries) {
      // q = a 10^(8 - X) rounded: scaled up for X <= 8, down for larger X.
      std::uint64_t q;
      if (x < -11) break;
      if (!(x <= 8 ? scaled_round(a, 8 - x, q) : scaled_down_round(a, x - 8, q))) break;
      if (q >= kPow10[9]) {  // rounded up to 10 digits, or x too small
        ++x;
        continue;
      }
      if (q < kPow10[8]) {  // x too large
        --x;
        continue;
      }
      // v is q 10^(x - 8), q of nine digits, the first not zero: the text is cut and pasted from them. The copies
      // are of fixed sizes (`out` has room for 48 characters); what they write past the end is overwritten by the
      // next text.
      if (std::signbit(v)) *out++ = '-';
      char digits[24] = {};
      put_digits9(digits, static_cast<std::uint32_t>(q), 9);
      int n = 9;  // significant digits without the trailing zeros
      while (digits[n - 1] == '0') --n;
      if (x >= 0 && x <= 8) {  // "123.45", "123"
        std::memcpy(out, digits, 16);
        out[x + 1] = '.';
        std::memcpy(out + x + 2, digits + x + 1, 8);
        return n > x + 1 ? out + n + 1 : out + x + 1;
      }
      if (x >= -4 && x < 0) {  // "0.00012345"
        std::memcpy(out, "0.0000", 6);
        char* const first = out + 1 - x;
        std::memcpy(first, digits, 16);
        return first + n;
      }
      // "1.2345e-07", "1e+09": the exponent with at least two digits (here at most two: -11 <= x <= 18).
      out[0] = digits[0];
      if (n > 1) {
        out[1] = '.';
        std::memcpy(out + 2, digits + 1, 8);
        out += n + 1;
      } else {
        out += 1;
      }
      *out++ = 'e';
      *out++ = x < 0 ? '-' : '+';
      std::memcpy(out, kDigitPairs + 2 * (x < 0 ? -x : x), 2);
      return out + 2;
    }
  }
  const std::to_chars_result r = std::to_chars(out, end, v, std::chars_format::general, 9);
  if (r.ec != std::errc()) throw std::length_error("TextBuffer: a number did not fit its conversion buffer");
  return r.ptr;
}

}  // namespace slvnav::engine
