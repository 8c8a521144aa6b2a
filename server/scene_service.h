#pragma once

// pto.v1.SceneService (proto/pto/v1/scene_service.proto) over a SceneRegistry.
//
// PutScene validates the scene (sceneFromProto, then core::Problem::create, which runs
// validateScene and generates the hypotheses) before storing it; nothing is ever planned here.
// Validation is cheap, so it runs inline on the gRPC thread. Errors map to status codes in one
// place (status_mapping.h); no exception leaves a handler.
//
// hypothesis_count is not stored by the registry: the service remembers it per (id, version)
// from PutScene and recomputes it (Problem::create on the stored scene) on a miss, e.g. for
// scenes loaded from disk after a restart. A stored scene that no longer validates reports 0.
//
// DeleteSceneResponse.versions is counted just before the remove, as the number of readable
// versions of the id. A PutScene of the same id racing with the delete can make it off by one
// (the registry's remove() does not report the number itself).

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "pto/server/scene_registry.h"
#include "pto/v1/scene_service.grpc.pb.h"

namespace pto::server {

class BearerTokenAuthenticator;
class Metrics;
class RoadmapCache;

/// Every method raw (wire_call.h): the token is checked before the request is parsed.
using RawSceneService = pto::v1::SceneService::WithRawCallbackMethod_PutScene<
    pto::v1::SceneService::WithRawCallbackMethod_GetScene<
        pto::v1::SceneService::WithRawCallbackMethod_ListScenes<
            pto::v1::SceneService::WithRawCallbackMethod_DeleteScene<
                pto::v1::SceneService::Service>>>>;

class SceneServiceImpl final : public RawSceneService {
 public:
  /// `registry` (and `auth`, `metrics` when given) must outlive the service and its server. With
  /// `auth`, every call needs a bearer token it accepts.
  /// `roadmap_cache`: told how each new version differs from the one before (RoadmapCache::
  /// derive), so jobs on it can start from the old version's roadmap; null: not told.
  explicit SceneServiceImpl(SceneRegistry& registry, const BearerTokenAuthenticator* auth = nullptr,
                            Metrics* metrics = nullptr, RoadmapCache* roadmap_cache = nullptr)
      : registry_(registry), auth_(auth), metrics_(metrics), roadmap_cache_(roadmap_cache) {}

  grpc::ServerUnaryReactor* PutScene(grpc::CallbackServerContext* context,
                                     const grpc::ByteBuffer* request,
                                     grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* GetScene(grpc::CallbackServerContext* context,
                                     const grpc::ByteBuffer* request,
                                     grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ListScenes(grpc::CallbackServerContext* context,
                                     const grpc::ByteBuffer* request,
                                     grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* DeleteScene(grpc::CallbackServerContext* context,
                                     const grpc::ByteBuffer* request,
                                     grpc::ByteBuffer* response) override;

 private:
  grpc::Status put(const pto::v1::PutSceneRequest& request, pto::v1::SceneInfo& response);
  grpc::Status get(const pto::v1::GetSceneRequest& request, pto::v1::GetSceneResponse& response);
  grpc::Status list(const pto::v1::ListScenesRequest& request,
                    pto::v1::ListScenesResponse& response);
  grpc::Status remove(const pto::v1::DeleteSceneRequest& request,
                      pto::v1::DeleteSceneResponse& response);

  /// The cached hypothesis count of (id, version), computed from `scene` on a miss.
  int hypothesisCount(const SceneRecord& record, const pto::v1::Scene& scene);
  /// As above, reading the scene from the registry on a miss (0 if it is gone).
  int hypothesisCount(const SceneRecord& record);
  void fillInfo(const SceneRecord& record, int hypothesis_count, pto::v1::SceneInfo& info) const;
  /// Tells the roadmap cache how `record`'s version differs from the one before it.
  void noteDiff(const SceneRecord& record, const pto::v1::Scene& scene,
                const std::optional<StoredScene>& before);

  template <typename Request, typename Response, typename Handler>
  grpc::ServerUnaryReactor* finishWith(grpc::CallbackServerContext* context, const char* method,
                                       const grpc::ByteBuffer* request, grpc::ByteBuffer* response,
                                       Handler&& handler);

  SceneRegistry& registry_;
  const BearerTokenAuthenticator* const auth_;
  Metrics* const metrics_;
  RoadmapCache* const roadmap_cache_;
  std::mutex counts_mutex_;
  std::map<std::pair<std::string, std::int64_t>, int> hypothesis_counts_;  // guarded
};

}  // namespace pto::server
