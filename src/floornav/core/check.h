// FLOORNAV_CHECK: for programmer errors (broken invariants), never for bad input. It aborts
// with file:line and the failed condition; expected failures return Expected (error.h).
#pragma once

#include <cstdio>
#include <cstdlib>

#define FLOORNAV_CHECK(cond)                                                                 \
  do {                                                                                       \
    if (!(cond)) {                                                                           \
      std::fprintf(stderr, "%s:%d: FLOORNAV_CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                          \
    }                                                                                        \
  } while (false)

#define FLOORNAV_CHECK_MSG(cond, msg)                                                            \
  do {                                                                                           \
    if (!(cond)) {                                                                               \
      std::fprintf(stderr, "%s:%d: FLOORNAV_CHECK failed: %s (%s)\n", __FILE__, __LINE__, #cond, \
                   msg);                                                                         \
      std::abort();                                                                              \
    }                                                                                            \
  } while (false)
