#pragma once

// pto.v1.PlannerService (proto/pto/v1/planner_service.proto) on a JobManager.
//
// Handlers run on gRPC's threads and never plan: they resolve the request (plan_request.h:
// scene, overrides, parameters, limits, validation), hand the problem to the JobManager's
// workers and answer, or start a JobStream that the job's listener feeds. Every error is a status
// naming the field at fault; no exception leaves a handler.

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include <grpcpp/grpcpp.h>

#include "pto/server/job_manager.h"
#include "pto/server/plan_request.h"
#include "pto/server/scene_registry.h"
#include "pto/v1/planner_service.grpc.pb.h"

namespace pto::server {

class BearerTokenAuthenticator;
class Metrics;
class PostgresJobStore;
struct StoredJob;

/// Every method raw (wire_call.h): the token is checked before the request is parsed.
using RawPlannerService = pto::v1::PlannerService::WithRawCallbackMethod_Plan<
    pto::v1::PlannerService::WithRawCallbackMethod_SubmitPlan<
        pto::v1::PlannerService::WithRawCallbackMethod_WatchJob<
            pto::v1::PlannerService::WithRawCallbackMethod_CancelJob<
                pto::v1::PlannerService::WithRawCallbackMethod_GetJob<
                    pto::v1::PlannerService::WithRawCallbackMethod_ListJobs<
                        pto::v1::PlannerService::WithRawCallbackMethod_GetServerInfo<
                            pto::v1::PlannerService::Service>>>>>>>;

class PlannerServiceImpl final : public RawPlannerService {
 public:
  struct Options {
    JobLimits limits;
    std::chrono::milliseconds progress_interval{250};
    const BearerTokenAuthenticator* auth = nullptr;  ///< optional: calls need a bearer token
    Metrics* metrics = nullptr;                      ///< optional
    /// A ListJobs page stops before it would pass this many bytes (half the message limit).
    std::size_t max_page_bytes = std::size_t{32} << 20;
    /// What GetServerInfo answers (the server fills it from its options).
    pto::v1::ServerInfo info;
    /// Optional: jobs shared with other replicas through PostgreSQL (--database-url). Then jobs
    /// are rows: SubmitPlan queues one for any replica, Plan runs its job here, and GetJob,
    /// WatchJob, CancelJob and ListJobs answer for every replica's jobs from the rows (a job
    /// this replica runs, from its local state).
    PostgresJobStore* store = nullptr;
  };

  /// `jobs` and `registry` (and the options' pointers) must outlive the service.
  PlannerServiceImpl(JobManager& jobs, const SceneRegistry& registry, Options options);

  grpc::ServerWriteReactor<grpc::ByteBuffer>* Plan(grpc::CallbackServerContext* context,
                                                   const grpc::ByteBuffer* request) override;
  grpc::ServerUnaryReactor* SubmitPlan(grpc::CallbackServerContext* context,
                                       const grpc::ByteBuffer* request,
                                       grpc::ByteBuffer* response) override;
  grpc::ServerWriteReactor<grpc::ByteBuffer>* WatchJob(grpc::CallbackServerContext* context,
                                                       const grpc::ByteBuffer* request) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* context,
                                      const grpc::ByteBuffer* request,
                                      grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* context,
                                   const grpc::ByteBuffer* request,
                                   grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext* context,
                                     const grpc::ByteBuffer* request,
                                     grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* GetServerInfo(grpc::CallbackServerContext* context,
                                          const grpc::ByteBuffer* request,
                                          grpc::ByteBuffer* response) override;
  /// Plan and WatchJob streams not yet done.
  [[nodiscard]] int openStreams() const { return open_streams_.load(); }

 private:
  /// Resolves and submits; OK with the job, or the error.
  grpc::Status submit(const pto::v1::PlanRequest& request,
                      std::optional<std::chrono::system_clock::time_point> deadline,
                      std::shared_ptr<Job>& job);
  /// The job in this replica's JobManager (with a store: one it runs now). With a store and
  /// `stored`, a job it does not run is read into `stored` (job stays null).
  grpc::Status findJob(const pto::v1::JobRequest& request, std::shared_ptr<Job>& job,
                       StoredJob* stored = nullptr) const;
  /// SubmitPlan with a store: a queued row for any replica.
  grpc::Status submitShared(const pto::v1::PlanRequest& request, pto::v1::Job& reply);
  /// ListJobs with a store: the rows' page, `offset` and `page_size` parsed already.
  grpc::Status listShared(const pto::v1::ListJobsRequest& request, std::optional<JobState> state,
                          std::size_t offset, int page_size,
                          pto::v1::ListJobsResponse& response) const;
  grpc::Status list(const pto::v1::ListJobsRequest& request,
                    pto::v1::ListJobsResponse& response) const;
  template <typename Request, typename Response, typename Handler>
  grpc::ServerUnaryReactor* unary(grpc::CallbackServerContext* context, const char* method,
                                  const grpc::ByteBuffer* request, grpc::ByteBuffer* response,
                                  Handler&& handler);
  grpc::ServerWriteReactor<grpc::ByteBuffer>* startStream(grpc::CallbackServerContext* context,
                                                          std::shared_ptr<Job> job, bool owns_job,
                                                          const char* method);
  grpc::ServerWriteReactor<grpc::ByteBuffer>* failedStream(const char* method,
                                                           grpc::Status status);

  /// SubmitPlan with a request_id: the job already submitted under it, if the server still knows
  /// it, else a new one (under one lock, so that concurrent retries make one job).
  grpc::Status submitOnce(const pto::v1::PlanRequest& request, std::shared_ptr<Job>& job);

  JobManager& jobs_;
  const SceneRegistry& registry_;
  const Options options_;
  std::mutex request_ids_mutex_;
  std::map<std::string, std::string> request_ids_;  ///< request_id -> job id (guarded)
  std::atomic<int> open_streams_{0};
};

}  // namespace pto::server
