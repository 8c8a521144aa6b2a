#include "pto/server/scene_service.h"

#include <chrono>
#include <limits>
#include <memory>

#include "pto/core/base/errors.h"
#include "pto/core/planning/problem.h"
#include "pto/io/scene_conversion.h"
#include "pto/server/bearer_auth.h"
#include "pto/server/metrics.h"
#include "pto/server/roadmap_cache.h"
#include "pto/server/scene_diff.h"
#include "pto/server/status_mapping.h"
#include "pto/server/wire_call.h"

namespace pto::server {
namespace {

// Converts and validates the scene; returns its hypothesis count. Throws core::InvalidInputError.
int validatedHypothesisCount(const pto::v1::Scene& scene) {
  const auto problem = core::Problem::create(io::sceneFromProto(scene));
  return problem->hypotheses().size();
}

std::int64_t unixMillis(std::chrono::system_clock::time_point time) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(time.time_since_epoch()).count();
}

}  // namespace

// Checks the token, parses the request, runs `handler` and finishes the call (wire_call.h).
template <typename Request, typename Response, typename Handler>
grpc::ServerUnaryReactor* SceneServiceImpl::finishWith(grpc::CallbackServerContext* context,
                                                       const char* method,
                                                       const grpc::ByteBuffer* request,
                                                       grpc::ByteBuffer* response,
                                                       Handler&& handler) {
  return answerUnary<Request, Response>(context, auth_, metrics_, method, *request, *response,
                                        std::forward<Handler>(handler));
}

grpc::ServerUnaryReactor* SceneServiceImpl::PutScene(grpc::CallbackServerContext* context,
                                                   const grpc::ByteBuffer* request,
                                                   grpc::ByteBuffer* response) {
  return finishWith<pto::v1::PutSceneRequest, pto::v1::SceneInfo>(
      context, "PutScene", request, response,
      [&](const pto::v1::PutSceneRequest& ask, pto::v1::SceneInfo& answer) { return put(ask, answer); });
}

grpc::ServerUnaryReactor* SceneServiceImpl::GetScene(grpc::CallbackServerContext* context,
                                                   const grpc::ByteBuffer* request,
                                                   grpc::ByteBuffer* response) {
  return finishWith<pto::v1::GetSceneRequest, pto::v1::GetSceneResponse>(
      context, "GetScene", request, response,
      [&](const pto::v1::GetSceneRequest& ask, pto::v1::GetSceneResponse& answer) { return get(ask, answer); });
}

grpc::ServerUnaryReactor* SceneServiceImpl::ListScenes(grpc::CallbackServerContext* context,
                                                   const grpc::ByteBuffer* request,
                                                   grpc::ByteBuffer* response) {
  return finishWith<pto::v1::ListScenesRequest, pto::v1::ListScenesResponse>(
      context, "ListScenes", request, response,
      [&](const pto::v1::ListScenesRequest& ask, pto::v1::ListScenesResponse& answer) { return list(ask, answer); });
}

grpc::ServerUnaryReactor* SceneServiceImpl::DeleteScene(grpc::CallbackServerContext* context,
                                                   const grpc::ByteBuffer* request,
                                                   grpc::ByteBuffer* response) {
  return finishWith<pto::v1::DeleteSceneRequest, pto::v1::DeleteSceneResponse>(
      context, "DeleteScene", request, response,
      [&](const pto::v1::DeleteSceneRequest& ask, pto::v1::DeleteSceneResponse& answer) { return remove(ask, answer); });
}

grpc::Status SceneServiceImpl::put(const pto::v1::PutSceneRequest& request,
                                   pto::v1::SceneInfo& response) {
  if (const auto error = checkSceneId(request.scene_id())) return toGrpcStatus(*error);
  if (!request.has_scene()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "scene: is required"};
  }
  int count = 0;
  try {
    count = validatedHypothesisCount(request.scene());
  } catch (const core::InvalidInputError& e) {
    // what() is "field: message"; an empty field gives "scene: message".
    const std::string prefix = e.field().empty() ? "scene" : "scene.";
    return {grpc::StatusCode::INVALID_ARGUMENT, prefix + e.what()};
  }
  // The version before, read first: a registry that keeps one version drops it in put().
  std::optional<StoredScene> before;
  if (roadmap_cache_ != nullptr) {
    auto latest = registry_.get(request.scene_id(), std::nullopt);
    if (latest) before = std::move(latest.value());
  }
  auto stored = registry_.put(request.scene_id(), request.scene());
  if (!stored) return toGrpcStatus(stored.error());
  const SceneRecord& record = stored.value();
  {
    const std::lock_guard<std::mutex> lock(counts_mutex_);
    hypothesis_counts_[{record.id, record.version}] = count;
  }
  noteDiff(record, request.scene(), before);
  fillInfo(record, count, response);
  return grpc::Status::OK;
}

void SceneServiceImpl::noteDiff(const SceneRecord& record, const pto::v1::Scene& scene,
                                const std::optional<StoredScene>& before) {
  if (roadmap_cache_ == nullptr) return;
  // `before` is the version before unless another PutScene of this id came between.
  const bool adjacent = before && before->record.version + 1 == record.version;
  std::optional<RoadmapCache::Derivation> d =
      adjacent ? versionDiff(*before->scene, record.id, record.version, scene)
               : previousVersionDiff(registry_, record.id, record.version, scene);
  if (d) roadmap_cache_->derive(record.id, d->from, record.version, std::move(d->changed));
}

grpc::Status SceneServiceImpl::get(const pto::v1::GetSceneRequest& request,
                                   pto::v1::GetSceneResponse& response) {
  std::optional<std::int64_t> version;
  if (request.version() != 0) version = request.version();
  auto stored = registry_.get(request.scene_id(), version);
  if (!stored) return toGrpcStatus(stored.error());
  const StoredScene& scene = stored.value();
  fillInfo(scene.record, hypothesisCount(scene.record, *scene.scene), *response.mutable_info());
  *response.mutable_scene() = *scene.scene;
  return grpc::Status::OK;
}

grpc::Status SceneServiceImpl::list(const pto::v1::ListScenesRequest& request,
                                    pto::v1::ListScenesResponse& response) {
  auto page = registry_.list(request.page_size(), request.page_token());
  if (!page) return toGrpcStatus(page.error());
  for (const SceneRecord& record : page.value().records) {
    fillInfo(record, hypothesisCount(record), *response.add_scenes());
  }
  response.set_next_page_token(page.value().next_page_token);
  return grpc::Status::OK;
}

grpc::Status SceneServiceImpl::remove(const pto::v1::DeleteSceneRequest& request,
                                      pto::v1::DeleteSceneResponse& response) {
  if (const auto error = checkSceneId(request.scene_id())) return toGrpcStatus(*error);
  const std::string& id = request.scene_id();
  // Count the readable versions first: remove() reports only whether the id existed.
  auto latest = registry_.get(id);
  if (!latest) return toGrpcStatus(latest.error());
  std::int64_t versions = 0;
  for (std::int64_t v = 1; v <= latest.value().record.version; ++v) {
    if (registry_.get(id, v).ok()) ++versions;
  }
  auto removed = registry_.remove(id);
  if (!removed) return toGrpcStatus(removed.error());
  if (!removed.value()) {
    return {grpc::StatusCode::NOT_FOUND, "scene_id: no scene '" + id + "'"};
  }
  {
    const std::lock_guard<std::mutex> lock(counts_mutex_);
    hypothesis_counts_.erase(
        hypothesis_counts_.lower_bound({id, std::numeric_limits<std::int64_t>::min()}),
        hypothesis_counts_.upper_bound({id, std::numeric_limits<std::int64_t>::max()}));
  }
  response.set_versions(versions);
  return grpc::Status::OK;
}

int SceneServiceImpl::hypothesisCount(const SceneRecord& record, const pto::v1::Scene& scene) {
  {
    const std::lock_guard<std::mutex> lock(counts_mutex_);
    const auto it = hypothesis_counts_.find({record.id, record.version});
    if (it != hypothesis_counts_.end()) return it->second;
  }
  int count = 0;
  try {
    count = validatedHypothesisCount(scene);
  } catch (const core::InvalidInputError&) {
    count = 0;  // stored by a server with other rules: report 0 rather than fail the read
  }
  const std::lock_guard<std::mutex> lock(counts_mutex_);
  hypothesis_counts_[{record.id, record.version}] = count;
  return count;
}

int SceneServiceImpl::hypothesisCount(const SceneRecord& record) {
  {
    const std::lock_guard<std::mutex> lock(counts_mutex_);
    const auto it = hypothesis_counts_.find({record.id, record.version});
    if (it != hypothesis_counts_.end()) return it->second;
  }
  auto stored = registry_.get(record.id, record.version);
  if (!stored) return 0;  // removed meanwhile
  return hypothesisCount(record, *stored.value().scene);
}

void SceneServiceImpl::fillInfo(const SceneRecord& record, int hypothesis_count,
                                pto::v1::SceneInfo& info) const {
  info.set_scene_id(record.id);
  info.set_version(record.version);
  info.set_digest(record.digest);
  info.set_created_unix_ms(unixMillis(record.created));
  info.set_hypothesis_count(hypothesis_count);
}

}  // namespace pto::server
