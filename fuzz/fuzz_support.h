#pragma once

// Shared by the fuzz targets: the input size cap and the rule that user input may only ever be
// rejected with core::InvalidInputError.

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include <google/protobuf/stubs/logging.h>

#include "pto/core/base/errors.h"

namespace pto::fuzz {

/// Inputs above this are skipped, as libFuzzer's -max_len would: a valid but enormous input only
/// measures the parser's speed.
inline constexpr std::size_t kMaxInputBytes = std::size_t{1} << 20;

/// Drops protobuf's log lines (e.g. "invalid UTF-8 data" for every mutated string), once.
inline void silenceProtobufLog() {
  static const bool silenced = [] {
    google::protobuf::SetLogHandler(nullptr);
    return true;
  }();
  (void)silenced;
}

/// Runs `body`; InvalidInputError is an expected outcome, any other exception aborts (a finding).
template <typename Body>
void expectOnlyInvalidInput(Body&& body) {
  try {
    body();
  } catch (const core::InvalidInputError&) {
    // Rejected input: the expected outcome.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unexpected exception: %s\n", e.what());
    std::abort();
  }
}

}  // namespace pto::fuzz
