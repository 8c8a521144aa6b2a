// Fuzz target: a pto.v1.PlanRequest in binary wire form -> resolvePlanRequest against a registry
// holding scenes/doors.json as "doors". resolvePlanRequest must never throw; it returns a status.
// Nothing here plans.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>

#include "fuzz_support.h"
#include "pto/io/scene_proto_file.h"
#include "pto/server/in_memory_scene_registry.h"
#include "pto/server/plan_request.h"
#include "pto/v1/planner_service.pb.h"

namespace {

const pto::server::InMemorySceneRegistry& registry() {
  static const auto* const stored = [] {
    auto* r = new pto::server::InMemorySceneRegistry();
    if (!r->put("doors", pto::io::loadSceneProtoFile(PTO_SOURCE_DIR "/scenes/doors.json"))) {
      std::fprintf(stderr, "plan_request_fuzz: cannot store scenes/doors.json\n");
      std::abort();
    }
    return r;
  }();
  return *stored;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > pto::fuzz::kMaxInputBytes) return 0;
  pto::fuzz::silenceProtobufLog();
  pto::v1::PlanRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  pto::server::JobLimits limits;
  limits.max_seconds = 60.0;
  limits.max_vertices = 1000000;
  pto::server::ResolvedPlan out;
  try {
    (void)pto::server::resolvePlanRequest(request, registry(), limits, std::nullopt, out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "resolvePlanRequest threw: %s\n", e.what());
    std::abort();
  }
  return 0;
}
