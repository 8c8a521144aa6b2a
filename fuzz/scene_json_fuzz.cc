// Fuzz target: scene JSON text -> parseSceneJson (JSON -> proto -> core -> validateScene) ->
// Problem::create. Nothing here plans.

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "pto/core/planning/problem.h"
#include "pto/io/scene_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > pto::fuzz::kMaxInputBytes) return 0;
  pto::fuzz::silenceProtobufLog();
  const std::string text(reinterpret_cast<const char*>(data), size);
  pto::fuzz::expectOnlyInvalidInput([&] {
    (void)pto::core::Problem::create(pto::io::parseSceneJson(text, "fuzz"));
  });
  return 0;
}
