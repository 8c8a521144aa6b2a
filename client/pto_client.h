#pragma once

// The client library: one object holding a channel to pto-server, with a method per call of
// pto.v1.SceneService and pto.v1.PlannerService (proto/pto/v1/), and the health check.
//
// Every method returns the grpc::Status of the call, with the server's message (which names the
// field at fault for INVALID_ARGUMENT); nothing is swallowed and nothing throws for a failed
// call. Every call has a deadline: the one given, else ConnectionOptions::default_timeout.
// Idempotent calls (get, list, delete, cancel, health) are retried on UNAVAILABLE with
// exponential backoff within that deadline; PutScene and the plan calls are not (each would
// make a new version or a new job).
//
// Thread safe: calls may be made from several threads at once. Depends only on the generated
// proto code and gRPC, not on the engine.

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <grpcpp/grpcpp.h>

#include "pto/client/connection_options.h"
#include "pto/v1/planner_service.grpc.pb.h"
#include "pto/v1/scene_service.grpc.pb.h"

namespace pto::client {

/// Called with every update of a stream, in order; return false to stop (the call is then
/// cancelled: for plan(), so is its job).
using UpdateCallback = std::function<bool(const pto::v1::PlanUpdate&)>;

class PtoClient {
 public:
  explicit PtoClient(ConnectionOptions options);
  /// For tests and callers that build their own channel.
  PtoClient(std::shared_ptr<grpc::Channel> channel, ConnectionOptions options);

  [[nodiscard]] const ConnectionOptions& options() const { return options_; }

  // ---- Scenes ----
  grpc::Status putScene(const std::string& id, const pto::v1::Scene& scene, pto::v1::SceneInfo* info,
                        std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  /// `version` 0: the latest.
  grpc::Status getScene(const std::string& id, std::int64_t version, pto::v1::GetSceneResponse* response,
                        std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  /// Every page, in order.
  grpc::Status listScenes(std::vector<pto::v1::SceneInfo>* scenes,
                          std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  grpc::Status deleteScene(const std::string& id, pto::v1::DeleteSceneResponse* response = nullptr,
                           std::optional<std::chrono::milliseconds> timeout = std::nullopt);

  // ---- Plans and jobs ----
  /// Plans and calls `on_update` with every update; `final` receives the last (PlanFinal). The
  /// call's deadline is `timeout`, else the request's time budget plus default_timeout (no
  /// budget: no deadline). OK with `final` set when the stream ended normally. When the stream
  /// ends UNAVAILABLE after its first update (the server serving it died), plan() re-attaches
  /// once with watchJob to the job id, within what is left of the deadline: replicas sharing jobs
  /// through PostgreSQL run the job again on another replica (docs/service.md, "Replicas"); a
  /// failed re-attach returns the stream's UNAVAILABLE.
  grpc::Status plan(const pto::v1::PlanRequest& request, const UpdateCallback& on_update,
                    pto::v1::PlanFinal* final,
                    std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  grpc::Status submitPlan(const pto::v1::PlanRequest& request, pto::v1::Job* job,
                          std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  /// Streams a job until it ends (no deadline unless `timeout`), or until `on_update` returns
  /// false (the job goes on).
  grpc::Status watchJob(const std::string& job_id, const UpdateCallback& on_update,
                        pto::v1::PlanFinal* final,
                        std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  grpc::Status cancelJob(const std::string& job_id, pto::v1::Job* job,
                         std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  /// `include_tree` false: the state and statistics without the best tree.
  grpc::Status getJob(const std::string& job_id, pto::v1::Job* job,
                      std::optional<std::chrono::milliseconds> timeout = std::nullopt,
                      bool include_tree = true);
  /// The server's version, limits and features (GetServerInfo).
  grpc::Status serverInfo(pto::v1::ServerInfo* info,
                          std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  /// Every page, newest first; JOB_STATE_UNSPECIFIED: all states.
  grpc::Status listJobs(pto::v1::JobState state, std::vector<pto::v1::Job>* jobs,
                        std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  /// Every page of the jobs `filter` selects (its state, label and scene_id; its paging fields
  /// are the client's), newest first.
  grpc::Status listJobs(const pto::v1::ListJobsRequest& filter, std::vector<pto::v1::Job>* jobs,
                        std::optional<std::chrono::milliseconds> timeout = std::nullopt);

  /// grpc.health.v1 Check of the whole server; `serving` tells whether it is SERVING.
  grpc::Status health(bool* serving, std::optional<std::chrono::milliseconds> timeout = std::nullopt);

 private:
  /// A context with the deadline and the token.
  void prepare(grpc::ClientContext& context, std::optional<std::chrono::milliseconds> timeout,
               std::optional<std::chrono::system_clock::time_point> deadline = std::nullopt) const;
  /// Runs `call(context)` until it succeeds, fails with another code than UNAVAILABLE, the
  /// retries are spent or the next try would pass the deadline.
  template <typename Call>
  grpc::Status retrying(std::optional<std::chrono::milliseconds> timeout, Call&& call) const;
  grpc::Status readStream(grpc::ClientContext& context,
                          grpc::ClientReaderInterface<pto::v1::PlanUpdate>& reader,
                          const UpdateCallback& on_update, pto::v1::PlanFinal* final) const;

  ConnectionOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pto::v1::SceneService::Stub> scenes_;
  std::unique_ptr<pto::v1::PlannerService::Stub> planner_;
};

}  // namespace pto::client
