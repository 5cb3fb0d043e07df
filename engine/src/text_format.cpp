// The number conversions of TextBuffer (text_format.hpp): exact decimal rounding in integer arithmetic for the
// values the output files hold, std::to_chars for everything else.
//
// A finite double is m 2^e with an integer m < 2^53. Its value times 10^d is then the integer N = m 10^d shifted by
// e, and printf's "%.{d}f" digits are N 2^e rounded to the nearest integer, ties to even (glibc and libstdc++ both
// round the exact binary value that way). With d <= 19 and m < 2^53, N < 2^117 fits an unsigned 128-bit integer, so
// the rounding is exact: the integer part of the shifted N, the discarded bits against one half. This costs a
// multiplication, a shift and the digit output: about 160 instructions a number on the paper's rows against about
// 610 for to_chars with a precision (its general printf algorithm; callgrind on a million normal values, d = 6 and
// 9); the output files are a few hundred thousand such numbers.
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

/// |v| 10^d rounded to the nearest integer (ties to even) into q, for finite v. False when the result may not fit
/// 64 bits (then the caller falls back to to_chars).
bool scaled_round(double v, int d, std::uint64_t& q) {
  // First in double: y = v 10^d rounded is within ulp(y) / 2 of the exact product, so when y's fractional part is
  // farther than that from one half, y's rounding is the exact one (u = y 2^-52 bounds ulp(y) from above; twice
  // that as margin). Ties and near-ties, and y >= 2^50, take the integer path below.
  static constexpr double kPow10Double[20] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,
                                              1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19};
  const double y = v * kPow10Double[d];  // 10^d is exact in double up to 10^22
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
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  const int biased = static_cast<int>((bits >> 52) & 0x7ff);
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

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/// Writes q as the decimal with d digits after the point ("%.{d}f" of q 10^-d); returns the end. The digits are
/// made right to left two at a time (divisions by the constant 100 are multiplications), then copied out in
/// fixed-size blocks: `out` has room for 48 characters (callers check), the digit buffer for a block read past its
/// 20 digits.
char* put_scaled(char* out, std::uint64_t q, int d) {
  char digits[48];
  char* const last = digits + 24;  // one past the last digit
  char* p = last;
  while (q >= 100) {
    const std::uint64_t pair = q % 100;
    q /= 100;
    p -= 2;
    std::memcpy(p, kDigitPairs + 2 * pair, 2);
  }
  if (q >= 10) {
    p -= 2;
    std::memcpy(p, kDigitPairs + 2 * q, 2);
  } else {
    *--p = static_cast<char>('0' + q);
  }
  // At least one digit before the point: "0.000123". d <= 19, so p stays inside the buffer.
  while (last - p < d + 1) *--p = '0';
  const long whole = (last - p) - d;  // 1..20
  std::memcpy(out, p, 24);
  if (d == 0) return out + whole;
  out[whole] = '.';
  std::memcpy(out + whole + 1, p + whole, 24);  // d <= 19 digits, the rest is overwritten by the next text
  return out + whole + 1 + d;
}

}  // namespace

char* format_fixed(char* out, char* end, double v, int decimals) {
  std::uint64_t q;
  if (std::isfinite(v) && decimals >= 0 && decimals <= 19 && end - out >= 48 &&
      scaled_round(std::abs(v), decimals, q)) {
    if (std::signbit(v)) *out++ = '-';  // printf keeps the sign of a negative value that rounds to zero
    return put_scaled(out, q, decimals);
  }
  const std::to_chars_result r = std::to_chars(out, end, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) throw std::length_error("TextBuffer: a number did not fit its conversion buffer");
  return r.ptr;
}

char* format_general9(char* out, char* end, double v) {
  // "%.9g": with X the decimal exponent of v rounded to 9 significant digits, fixed notation with 8 - X decimals
  // when -4 <= X < 9, trailing zeros (and a bare point) removed; otherwise exponent notation (to_chars).
  const double a = std::abs(v);
  if (std::isfinite(v) && a != 0.0 && a >= 1e-5 && a < 1e9 && end - out >= 48) {
    // An estimate of X from the binary exponent (within one of the truth), corrected by the digit count of q.
    int e2;
    std::frexp(a, &e2);  // a = f 2^e2, 0.5 <= f < 1
    int x = static_cast<int>(std::floor((e2 - 1) * 0.30102999566398120));
    for (int tries = 0; tries < 3; ++tries) {
      const int d = 8 - x;
      if (d < 0 || d > 19) break;
      std::uint64_t q;
      if (!scaled_round(a, d, q)) break;
      if (q >= kPow10[9]) {  // rounded up to 10 digits, or x too small
        ++x;
        continue;
      }
      if (q < kPow10[8]) {  // x too large
        --x;
        continue;
      }
      if (x < -4 || x > 8) break;  // exponent notation: to_chars
      if (std::signbit(v)) *out++ = '-';
      int digits = d;
      while (digits > 0 && q % 10 == 0) {
        q /= 10;
        --digits;
      }
      return put_scaled(out, q, digits);
    }
  }
  const std::to_chars_result r = std::to_chars(out, end, v, std::chars_format::general, 9);
  if (r.ec != std::errc()) throw std::length_error("TextBuffer: a number did not fit its conversion buffer");
  return r.ptr;
}

}  // namespace slvnav::engine
