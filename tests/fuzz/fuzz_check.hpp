#pragma once
// The invariant check of the fuzz harnesses (tests/fuzz): a broken promise of the code under
// test prints what was promised and where, then aborts, so that libFuzzer reports it as a crash
// and keeps the input as a reproducer. Used for documented behaviour only, never for a guess.
#include <cstdio>
#include <cstdlib>

#define CONVOY_FUZZ_CHECK(condition, promise)                                                  \
  do {                                                                                         \
    if (!(condition)) {                                                                        \
      std::fprintf(stderr, "%s:%d: fuzz check failed: %s (%s)\n", __FILE__, __LINE__, promise, \
                   #condition);                                                                \
      std::abort();                                                                            \
    }                                                                                          \
  } while (false)
