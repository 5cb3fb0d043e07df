// The fuzz targets' check of a promise the code under test makes (increasing timestamps, finite values, ...): a
// broken one aborts, which libFuzzer reports as a finding with the input that caused it.
#pragma once

#include <cstdio>
#include <cstdlib>

#define FUZZ_CHECK(cond)                                                                  \
  do {                                                                                    \
    if (!(cond)) {                                                                        \
      std::fprintf(stderr, "%s:%d: broken promise: %s\n", __FILE__, __LINE__, #cond);     \
      std::abort();                                                                       \
    }                                                                                     \
  } while (0)
