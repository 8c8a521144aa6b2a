#pragma once

// The web view's JSON endpoints (docs/service.md, "Web view"), independent of HTTP: each takes
// the request's path parameter, query parameters or body and returns the reply's status and
// document. Documents are pto.v1 messages in the proto JSON mapping with the field names of the
// .proto, the same documents the CLI writes (`pto job get --out`, `pto scene get -o`).
//
//   GET  /api/scenes                 pto.v1.ListScenesResponse (latest version of each scene)
//   GET  /api/scenes/ID[?version=N]  pto.v1.GetSceneResponse
//   GET  /api/jobs[?state=&label=&scene=&limit=]  pto.v1.ListJobsResponse, newest first
//   GET  /api/jobs/ID                pto.v1.Job with its best tree
//   GET  /api/jobs/ID/tree           pto.v1.PlanImprovement: the best tree with its costs
//   GET  /api/jobs/ID/scene          pto.v1.GetSceneResponse: the scene the job plans on
//   GET  /api/jobs/ID/arm            a mobile manipulator's links at the best tree's start,
//                                    observation and goal nodes (see armPoses)
//   POST /api/jobs                   body: pto.v1.PlanRequest naming a stored scene -> pto.v1.Job
//   POST /api/jobs/ID/cancel         pto.v1.Job
//
// Every client-supplied string and size has a limit (below); a value past it, an unknown or
// repeated query parameter, or a malformed one is a WebError naming the parameter or field
// ("state: ...", "limit: ...", "body.overrides.time_budget: ..."). Thread safe.

#include <cstddef>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "pto/server/job_manager.h"
#include "pto/server/plan_request.h"
#include "pto/server/postgres_job_store.h"
#include "pto/server/scene_registry.h"
#include "pto/v1/scene_service.pb.h"

namespace pto::server {

class Metrics;

/// Longest job id accepted in a path (the server's ids are about 25 characters).
inline constexpr std::size_t kMaxWebJobIdLength = 64;
/// Longest label: the `label` filter and a submitted PlanRequest's label, bytes.
inline constexpr std::size_t kMaxWebLabelLength = 256;
/// Longest value of any other query parameter, bytes.
inline constexpr std::size_t kMaxWebQueryValueLength = 256;
/// Most query parameters in one request.
inline constexpr std::size_t kMaxWebQueryParameters = 8;
/// Largest request body (POST /api/jobs), bytes.
inline constexpr std::size_t kMaxWebBodyBytes = 64 * 1024;
/// Jobs or scenes in one listing: `limit` is 1..kMaxWebListLimit, kDefaultWebListLimit when absent.
inline constexpr int kMaxWebListLimit = 1000;
inline constexpr int kDefaultWebListLimit = 100;

/// A request the web view refuses: the HTTP status, the gRPC-style code name
/// ("INVALID_ARGUMENT", "NOT_FOUND", ...) and "field: message".
class WebError : public std::runtime_error {
 public:
  WebError(int http_status, std::string code, const std::string& message)
      : std::runtime_error(message), http_status_(http_status), code_(std::move(code)) {}
  [[nodiscard]] int httpStatus() const { return http_status_; }
  [[nodiscard]] const std::string& code() const { return code_; }
  /// {"code": ..., "message": ...}
  [[nodiscard]] std::string json() const;

 private:
  int http_status_;
  std::string code_;
};

/// A successful reply: status 200 (201 for a submitted job) and a JSON document.
struct WebReply {
  int status = 200;
  std::string body;
};

/// Query parameters as the HTTP layer parsed them (repeats kept, so that they can be refused).
using WebQuery = std::multimap<std::string, std::string>;

class WebApi {
 public:
  struct Options {
    JobLimits limits;            ///< the server's per-job limits, as for gRPC submissions
    Metrics* metrics = nullptr;  ///< optional: submissions are counted as gRPC's are
    /// Optional (--database-url): the job rows the replicas share. With it, submissions become
    /// rows run by this replica, the listing is the cluster's, and a job another replica runs
    /// is read (job, tree, scene) and cancelled through its row; its live events and arm poses
    /// are served by the replica that runs it (404 here, naming that).
    PostgresJobStore* store = nullptr;
  };

  /// `jobs` and `registry` (and options.metrics) must outlive the WebApi.
  WebApi(JobManager& jobs, const SceneRegistry& registry, Options options);

  [[nodiscard]] WebReply scenes(const WebQuery& query) const;
  [[nodiscard]] WebReply scene(const std::string& scene_id, const WebQuery& query) const;
  [[nodiscard]] WebReply jobs(const WebQuery& query) const;
  [[nodiscard]] WebReply job(const std::string& job_id) const;
  [[nodiscard]] WebReply jobTree(const std::string& job_id) const;
  [[nodiscard]] WebReply jobScene(const std::string& job_id) const;
  /// {"improvements": N, "poses": [{"node": i, "links": [[x0, y0, x1, y1], ...] (each link's
  /// frame origin joined to its parent's, metres, top-down), "camera": [x, y, yaw] (the optical
  /// axis' heading), "body": [pto.v1.Solid, ...] (the links' collision shapes, world poses)}]}
  /// for the nodes of kind START, OBSERVATION and GOAL; "poses" is empty for other robots and
  /// before the first tree. Forward kinematics is core's (ArmModel).
  [[nodiscard]] WebReply jobArm(const std::string& job_id) const;
  [[nodiscard]] WebReply submit(const std::string& body);
  [[nodiscard]] WebReply cancel(const std::string& job_id);

  /// The job, or WebError "job_id: ..." (malformed: 400, unknown: 404).
  [[nodiscard]] std::shared_ptr<Job> findJob(const std::string& job_id) const;

 private:
  [[nodiscard]] std::shared_ptr<Job> localJob(const std::string& job_id) const;
  [[nodiscard]] pto::v1::GetSceneResponse storedScene(const std::string& scene_id,
                                                      std::int64_t version) const;
  /// The job if this replica has it; else (with a store) its row in `row`; else WebError 404.
  [[nodiscard]] std::shared_ptr<Job> findJobOrRow(const std::string& job_id, StoredJob& row) const;
  [[nodiscard]] WebReply storedJobs(const JobFilter& filter, int limit) const;
  [[nodiscard]] WebReply storedJobScene(const StoredJob& row) const;
  [[nodiscard]] std::shared_ptr<Job> submitJob(const pto::v1::PlanRequest& request,
                                               ResolvedPlan plan);

  JobManager& jobs_;
  const SceneRegistry& registry_;
  const Options options_;
};

}  // namespace pto::server
