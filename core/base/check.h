#pragma once

#include <cstdio>
#include <cstdlib>

// Two checks with distinct meanings (input validation throws InvalidInputError instead):
// PTO_DEMAND is an always-on invariant; PTO_ASSERT is checked in debug builds only.
#define PTO_DEMAND(condition)                                                             \
  do {                                                                                    \
    if (!(condition)) {                                                                   \
      std::fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                       \
    }                                                                                     \
  } while (false)

#ifdef NDEBUG
#define PTO_ASSERT(condition) \
  do {                        \
  } while (false)
#else
#define PTO_ASSERT(condition) PTO_DEMAND(condition)
#endif
