// Writes the seed corpora of the fuzz targets from the shipped scenes: fuzz/corpus/scene_json/
// (copies of scenes/*.json, next to the regression inputs kept there), scene_proto/ (the binary
// wire form of every scene_json/ file) and plan_request/ (stored and inline PlanRequests, with
// overrides and parameters). Usage: pto-fuzz-corpus SOURCE_DIR
// The output is committed; rerun after changing the shipped scenes or the schema.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "pto/io/scene_proto_file.h"
#include "pto/v1/planner_service.pb.h"

namespace {

namespace fs = std::filesystem;

void write(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
  std::printf("%s (%zu bytes)\n", path.c_str(), bytes.size());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SOURCE_DIR\n", argv[0]);
    return 2;
  }
  const fs::path source = argv[1];
  const fs::path corpus = source / "fuzz" / "corpus";

  pto::v1::PlanRequest stored;
  stored.mutable_stored()->set_scene_id("doors");
  write(corpus / "plan_request" / "stored_doors.pb", stored.SerializeAsString());
  stored.mutable_stored()->set_version(1);
  (*stored.mutable_parameters())["connection"] = "k_nearest";
  (*stored.mutable_parameters())["sampler.camera"] = "0.5";
  (*stored.mutable_parameters())["cost.dimension_weights"] = "1,1,0.3";
  stored.mutable_overrides()->set_time_budget(2.0);
  stored.mutable_overrides()->set_seed(7);
  stored.set_label("fuzz seed");
  write(corpus / "plan_request" / "stored_doors_parameters.pb", stored.SerializeAsString());

  for (const auto& entry : fs::directory_iterator(source / "scenes")) {
    if (entry.path().extension() != ".json") continue;
    const std::string name = entry.path().stem().string();
    fs::copy_file(entry.path(), corpus / "scene_json" / entry.path().filename(),
                  fs::copy_options::overwrite_existing);
    const pto::v1::Scene scene = pto::io::loadSceneProtoFile(entry.path().string());
    pto::v1::PlanRequest inline_request;
    *inline_request.mutable_inline_scene() = scene;
    inline_request.mutable_overrides()->set_max_vertices(5000);
    (*inline_request.mutable_parameters())["gamma_factor"] = "1.5";
    write(corpus / "plan_request" / ("inline_" + name + ".pb"), inline_request.SerializeAsString());
  }
  // Every JSON seed, shipped scene or regression input, also in wire form.
  for (const auto& entry : fs::directory_iterator(corpus / "scene_json")) {
    const pto::v1::Scene scene = pto::io::loadSceneProtoFile(entry.path().string());
    write(corpus / "scene_proto" / (entry.path().stem().string() + ".pb"),
          scene.SerializeAsString());
  }
  return 0;
}
