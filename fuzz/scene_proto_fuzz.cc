// Fuzz target: a pto.v1.Scene in binary wire form, as gRPC delivers it -> sceneFromProto ->
// Problem::create (which validates). Nothing here plans.

#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "pto/core/planning/problem.h"
#include "pto/io/scene_conversion.h"
#include "pto/v1/scene.pb.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > pto::fuzz::kMaxInputBytes) return 0;
  pto::fuzz::silenceProtobufLog();
  pto::v1::Scene proto;
  if (!proto.ParseFromArray(data, static_cast<int>(size))) return 0;
  pto::fuzz::expectOnlyInvalidInput([&] {
    (void)pto::core::Problem::create(pto::io::sceneFromProto(proto));
  });
  return 0;
}
