#include "pto/server/web/web_api.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <set>
#include <vector>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "pto/core/robot/arm_model.h"
#include "pto/server/job_conversion.h"
#include "pto/server/metrics.h"
#include "pto/io/scene_conversion.h"
#include "pto/server/web/job_event_stream.h"
#include "pto/v1/scene_service.pb.h"

namespace pto::server {
namespace {

// How long a cancel of another replica's job waits for its final state.
constexpr std::chrono::milliseconds kWebCancelWait{1000};

WebError badRequest(const std::string& message) { return {400, "INVALID_ARGUMENT", message}; }

WebError noTreeYet(const std::string& job_id) {
  return {404, "NOT_FOUND", "job_id: job '" + job_id + "' has no tree yet"};
}

WebError fromStatus(const grpc::Status& status) {
  switch (status.error_code()) {
    case grpc::StatusCode::NOT_FOUND:
      return {404, "NOT_FOUND", status.error_message()};
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return {429, "RESOURCE_EXHAUSTED", status.error_message()};
    case grpc::StatusCode::UNAVAILABLE:
      return {503, "UNAVAILABLE", status.error_message()};
    case grpc::StatusCode::FAILED_PRECONDITION:
      return {409, "FAILED_PRECONDITION", status.error_message()};
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return {400, "DEADLINE_EXCEEDED", status.error_message()};
    default:
      return badRequest(status.error_message());
  }
}

WebError fromRegistry(const RegistryError& error) {
  switch (error.code) {
    case RegistryErrorCode::kNotFound:
      return {404, "NOT_FOUND", error.toString()};
    case RegistryErrorCode::kStorage:
      return {500, "INTERNAL", error.toString()};
    case RegistryErrorCode::kInvalidArgument:
      break;
  }
  return badRequest(error.toString());
}

std::int64_t unixMillis(std::chrono::system_clock::time_point time) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(time.time_since_epoch()).count();
}

// The query's parameters, each at most once, each known and within its length limit.
class QueryReader {
 public:
  QueryReader(const WebQuery& query, std::set<std::string> known) : query_(query) {
    if (query.size() > kMaxWebQueryParameters) {
      throw badRequest("query: more than " + std::to_string(kMaxWebQueryParameters) +
                       " parameters");
    }
    for (const auto& [name, value] : query) {
      if (known.count(name) == 0) {
        std::string list;
        for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
        throw badRequest(name.substr(0, 64) + ": unknown query parameter; known: " +
                         (list.empty() ? "none" : list));
      }
      if (query.count(name) > 1) throw badRequest(name + ": given more than once");
      const std::size_t limit = name == "label" ? kMaxWebLabelLength : kMaxWebQueryValueLength;
      if (value.size() > limit) {
        throw badRequest(name + ": longer than " + std::to_string(limit) + " bytes");
      }
    }
  }

  [[nodiscard]] std::string text(const std::string& name) const {
    const auto it = query_.find(name);
    return it == query_.end() ? std::string() : it->second;
  }

  /// The integer in [low, high], or `fallback` when absent.
  [[nodiscard]] std::int64_t integer(const std::string& name, std::int64_t low, std::int64_t high,
                                     std::int64_t fallback) const {
    const auto it = query_.find(name);
    if (it == query_.end()) return fallback;
    const std::string& v = it->second;
    std::int64_t value = 0;
    const auto result = std::from_chars(v.data(), v.data() + v.size(), value);
    if (v.empty() || result.ec != std::errc() || result.ptr != v.data() + v.size()) {
      throw badRequest(name + ": not an integer: '" + v.substr(0, 32) + "'");
    }
    if (value < low || value > high) {
      throw badRequest(name + ": must be between " + std::to_string(low) + " and " +
                       std::to_string(high) + ", got " + std::to_string(value));
    }
    return value;
  }

 private:
  const WebQuery& query_;
};

std::optional<JobState> parseState(const std::string& text) {
  if (text.empty()) return std::nullopt;
  for (JobState s : {JobState::kQueued, JobState::kRunning, JobState::kDone, JobState::kCancelled,
                     JobState::kFailed}) {
    if (text == toString(s)) return s;
  }
  throw badRequest("state: unknown job state '" + text.substr(0, 32) +
                   "'; known: queued, running, done, cancelled, failed");
}

void fillSceneInfo(const SceneRecord& record, pto::v1::SceneInfo& info) {
  info.set_scene_id(record.id);
  info.set_version(record.version);
  info.set_digest(record.digest);
  info.set_created_unix_ms(unixMillis(record.created));
}

}  // namespace

std::string WebError::json() const {
  google::protobuf::Struct s;
  (*s.mutable_fields())["code"].set_string_value(code_);
  (*s.mutable_fields())["message"].set_string_value(what());
  return toWebJson(s);
}

WebApi::WebApi(JobManager& jobs, const SceneRegistry& registry, Options options)
    : jobs_(jobs), registry_(registry), options_(options) {}

WebReply WebApi::scenes(const WebQuery& query) const {
  const QueryReader q(query, {"limit", "page_token"});
  const auto limit = static_cast<int>(q.integer("limit", 1, kMaxWebListLimit, kDefaultWebListLimit));
  auto page = registry_.list(limit, q.text("page_token"));
  if (!page) throw fromRegistry(page.error());
  pto::v1::ListScenesResponse response;
  for (const SceneRecord& record : page.value().records) fillSceneInfo(record, *response.add_scenes());
  response.set_next_page_token(page.value().next_page_token);
  return {200, toWebJson(response)};
}

WebReply WebApi::scene(const std::string& scene_id, const WebQuery& query) const {
  const QueryReader q(query, {"version"});
  if (scene_id.size() > kMaxSceneIdLength) {
    throw badRequest("scene_id: longer than " + std::to_string(kMaxSceneIdLength) + " characters");
  }
  const std::int64_t version = q.integer("version", 0, INT64_MAX, 0);
  return {200, toWebJson(storedScene(scene_id, version))};
}

// A stored scene version (0: the latest) as GetScene answers it.
pto::v1::GetSceneResponse WebApi::storedScene(const std::string& scene_id,
                                              std::int64_t version) const {
  auto stored = registry_.get(scene_id, version == 0 ? std::nullopt : std::optional(version));
  if (!stored) throw fromRegistry(stored.error());
  pto::v1::GetSceneResponse response;
  fillSceneInfo(stored.value().record, *response.mutable_info());
  *response.mutable_scene() = *stored.value().scene;
  return response;
}

WebReply WebApi::jobs(const WebQuery& query) const {
  const QueryReader q(query, {"state", "label", "scene", "limit"});
  const std::optional<JobState> state = parseState(q.text("state"));
  const std::string label = q.text("label");
  const std::string scene = q.text("scene");
  const auto limit = static_cast<int>(q.integer("limit", 1, kMaxWebListLimit, kDefaultWebListLimit));
  if (options_.store != nullptr) {
    return storedJobs(JobFilter{state, label, scene, /*label_contains=*/true}, limit);
  }
  pto::v1::ListJobsResponse response;
  for (const JobSnapshot& s : jobs_.list(state)) {
    if (!label.empty() && s.meta.label.find(label) == std::string::npos) continue;
    if (!scene.empty() && s.meta.scene_id != scene) continue;
    if (response.jobs_size() >= limit) break;
    *response.add_jobs() = jobToProto(s, /*with_best=*/false);
  }
  return {200, toWebJson(response)};
}

// The cluster's jobs, newest first, from the shared rows (without trees).
WebReply WebApi::storedJobs(const JobFilter& filter, int limit) const {
  std::vector<pto::v1::Job> rows;
  bool more = false;
  const grpc::Status status = options_.store->list(filter, 0, limit, rows, more);
  if (!status.ok()) throw fromStatus(status);
  pto::v1::ListJobsResponse response;
  for (pto::v1::Job& job : rows) *response.add_jobs() = std::move(job);
  return {200, toWebJson(response)};
}

// The job this server (with a store: this replica) runs or has kept, or null; the id checked.
std::shared_ptr<Job> WebApi::localJob(const std::string& job_id) const {
  if (job_id.empty()) throw badRequest("job_id: is required");
  if (job_id.size() > kMaxWebJobIdLength) {
    throw badRequest("job_id: longer than " + std::to_string(kMaxWebJobIdLength) + " characters");
  }
  return options_.store != nullptr ? options_.store->local(job_id) : jobs_.find(job_id);
}

std::shared_ptr<Job> WebApi::findJob(const std::string& job_id) const {
  auto job = localJob(job_id);
  if (!job) {
    const std::string where = options_.store != nullptr ? " on this replica" : "";
    throw WebError(404, "NOT_FOUND", "job_id: no job '" + job_id + "'" + where);
  }
  return job;
}

std::shared_ptr<Job> WebApi::findJobOrRow(const std::string& job_id, StoredJob& row) const {
  if (options_.store == nullptr) return findJob(job_id);
  if (auto job = localJob(job_id)) return job;
  const grpc::Status status = options_.store->get(job_id, row);
  if (!status.ok()) throw fromStatus(status);
  return nullptr;
}

WebReply WebApi::job(const std::string& job_id) const {
  StoredJob row;
  const auto job = findJobOrRow(job_id, row);
  if (job == nullptr) return {200, toWebJson(row.job)};
  return {200, toWebJson(jobToProto(job->snapshot(), /*with_best=*/true))};
}

WebReply WebApi::jobTree(const std::string& job_id) const {
  StoredJob row;
  const auto job = findJobOrRow(job_id, row);
  if (job == nullptr) {
    if (!row.job.has_best()) throw noTreeYet(job_id);
    return {200, toWebJson(row.job.best())};
  }
  const JobSnapshot s = job->snapshot();
  if (!s.best) throw noTreeYet(job_id);
  return {200, toWebJson(improvementToProto(s))};
}

WebReply WebApi::jobScene(const std::string& job_id) const {
  StoredJob row;
  const auto job = findJobOrRow(job_id, row);
  if (job == nullptr) return storedJobScene(row);
  const JobSnapshot s = job->snapshot();
  pto::v1::GetSceneResponse response;
  if (!s.meta.scene_id.empty()) {
    response.mutable_info()->set_scene_id(s.meta.scene_id);
    response.mutable_info()->set_version(s.meta.scene_version);
  }
  response.mutable_info()->set_hypothesis_count(
      static_cast<std::int32_t>(job->problem()->hypotheses().size()));
  *response.mutable_scene() = io::sceneToProto(job->problem()->scene());
  // The arm's description can be large and the page does not read it.
  response.mutable_scene()->mutable_robot()->mutable_arm()->clear_urdf();
  return {200, toWebJson(response)};
}

// Another replica's job: the stored scene version it plans on (the request's overrides are not
// in the row; the tree's nodes carry the start). An inline scene stays with that replica.
WebReply WebApi::storedJobScene(const StoredJob& row) const {
  const pto::v1::SceneRef& ref = row.job.scene();
  if (ref.scene_id().empty()) {
    throw WebError(404, "NOT_FOUND",
                   "job_id: job '" + row.job.job_id() +
                       "' plans an inline scene, which only the replica running it holds");
  }
  pto::v1::GetSceneResponse response = storedScene(ref.scene_id(), ref.version());
  response.mutable_scene()->mutable_robot()->mutable_arm()->clear_urdf();
  return {200, toWebJson(response)};
}

WebReply WebApi::jobArm(const std::string& job_id) const {
  const auto job = findJob(job_id);
  const JobSnapshot s = job->snapshot();
  google::protobuf::Struct out;
  (*out.mutable_fields())["improvements"].set_number_value(static_cast<double>(s.improvements));
  google::protobuf::ListValue* poses = (*out.mutable_fields())["poses"].mutable_list_value();
  const core::Problem& problem = *job->problem();
  if (s.best && problem.chain()) {
    core::ArmModel arm(problem.chain(), problem.scene().robot);
    for (std::size_t i = 0; i < s.best->nodes.size(); ++i) {
      const core::PathTreeNode& node = s.best->nodes[i];
      if (node.kind != core::PathTreeNodeKind::kStart &&
          node.kind != core::PathTreeNodeKind::kObservation &&
          node.kind != core::PathTreeNodeKind::kGoal) {
        continue;
      }
      arm.place(node.configuration.data());
      google::protobuf::Struct pose;
      (*pose.mutable_fields())["node"].set_number_value(static_cast<double>(i));
      auto* links = (*pose.mutable_fields())["links"].mutable_list_value();
      for (int l = 1; l < arm.chain().linkCount(); ++l) {
        const Eigen::Vector3d a = arm.linkPose(arm.chain().parentLink(l)).translation();
        const Eigen::Vector3d b = arm.linkPose(l).translation();
        auto* segment = links->add_values()->mutable_list_value();
        for (double v : {a.x(), a.y(), b.x(), b.y()}) segment->add_values()->set_number_value(v);
      }
      const Eigen::Isometry3d camera = arm.cameraPose();
      auto* cam = (*pose.mutable_fields())["camera"].mutable_list_value();
      const Eigen::Vector3d axis = camera.linear().col(0);
      for (double v : {camera.translation().x(), camera.translation().y(),
                       std::atan2(axis.y(), axis.x())}) {
        cam->add_values()->set_number_value(v);
      }
      core::Scene body;
      body.obstacles = arm.bodySolids(/*without_camera_body=*/false);
      const pto::v1::Scene body_proto = io::sceneToProto(body);
      auto* solids = (*pose.mutable_fields())["body"].mutable_list_value();
      for (const pto::v1::Solid& solid : body_proto.obstacles()) {
        (void)google::protobuf::util::JsonStringToMessage(
            toWebJson(solid), solids->add_values()->mutable_struct_value());
      }
      *poses->add_values()->mutable_struct_value() = std::move(pose);
    }
  }
  return {200, toWebJson(out)};
}

WebReply WebApi::submit(const std::string& body) {
  if (body.size() > kMaxWebBodyBytes) {
    throw WebError(413, "INVALID_ARGUMENT",
                   "body: larger than " + std::to_string(kMaxWebBodyBytes) + " bytes");
  }
  pto::v1::PlanRequest request;
  const auto parsed = google::protobuf::util::JsonStringToMessage(body, &request);
  if (!parsed.ok()) {
    throw badRequest("body: not a pto.v1.PlanRequest in JSON: " +
                     std::string(parsed.message()).substr(0, 200));
  }
  // No inline scenes: a stored one, or (from_job) the scene of a finished job's tree.
  if (request.has_inline_scene() || (!request.has_stored() && !request.has_from_job())) {
    throw badRequest(
        "scene_source: the web view plans stored scenes only (give stored.scene_id or from_job)");
  }
  if (request.label().size() > kMaxWebLabelLength) {
    throw badRequest("label: longer than " + std::to_string(kMaxWebLabelLength) + " bytes");
  }
  ResolvedPlan plan;
  const grpc::Status status =
      resolvePlanRequest(request, registry_, options_.limits, std::nullopt, plan, &jobs_);
  if (!status.ok()) throw fromStatus(status);
  const auto job = submitJob(request, std::move(plan));
  return {201, toWebJson(jobToProto(job->snapshot(), /*with_best=*/false))};
}

// Runs the plan here: as a job row this replica owns (with a store) or in the local queue.
std::shared_ptr<Job> WebApi::submitJob(const pto::v1::PlanRequest& request, ResolvedPlan plan) {
  std::shared_ptr<Job> job;
  if (options_.store != nullptr) {
    const grpc::Status status = options_.store->submitOwned(request, std::move(plan), job);
    if (options_.metrics != nullptr) {
      status.ok() ? options_.metrics->jobSubmitted() : options_.metrics->jobRejected();
    }
    if (!status.ok()) throw fromStatus(status);
    return job;
  }
  job = jobs_.submit(plan.problem, std::move(plan.meta));
  if (!job) {
    if (options_.metrics != nullptr) options_.metrics->jobRejected();
    if (!jobs_.accepting()) throw WebError(503, "UNAVAILABLE", "the server is shutting down");
    throw WebError(429, "RESOURCE_EXHAUSTED", "the job queue is full; retry later");
  }
  if (options_.metrics != nullptr) options_.metrics->jobSubmitted();
  return job;
}

WebReply WebApi::cancel(const std::string& job_id) {
  StoredJob row;
  const auto job = findJobOrRow(job_id, row);
  if (job == nullptr) {
    pto::v1::Job cancelled;
    const grpc::Status status = options_.store->cancel(job_id, kWebCancelWait, cancelled);
    if (!status.ok()) throw fromStatus(status);
    return {200, toWebJson(cancelled)};
  }
  jobs_.cancel(job->id(), "cancelled from the web view");
  return {200, toWebJson(jobToProto(job->snapshot(), /*with_best=*/false))};
}

}  // namespace pto::server
