#include "pto/server/planner_service.h"

#include <algorithm>
#include <charconv>
#include <iterator>
#include <string>

#include "pto/core/base/errors.h"
#include "pto/server/bearer_auth.h"
#include "pto/server/job_conversion.h"
#include "pto/server/job_stream.h"
#include "pto/server/metrics.h"
#include "pto/server/postgres_job_store.h"
#include "pto/server/remote_job_stream.h"
#include "pto/server/request_limits.h"
#include "pto/server/status_mapping.h"
#include "pto/server/wire_call.h"

namespace pto::server {
namespace {

constexpr int kDefaultJobPageSize = 100;
constexpr int kMaxJobPageSize = 1000;
constexpr std::chrono::milliseconds kCancelWait{1000};
// Past this many remembered request ids, those of jobs no longer known are forgotten.
constexpr std::size_t kMaxRememberedRequestIds = 1024;

bool listed(const JobSnapshot& s, const pto::v1::ListJobsRequest& request) {
  return (request.label().empty() || s.meta.label == request.label()) &&
         (request.scene_id().empty() || s.meta.scene_id == request.scene_id());
}

// A stream that only reports an error: finishes at once and deletes itself when done.
class FailedStream final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  explicit FailedStream(const grpc::Status& status) { Finish(status); }
  void OnDone() override { delete this; }
};

}  // namespace

PlannerServiceImpl::PlannerServiceImpl(JobManager& jobs, const SceneRegistry& registry,
                                       Options options)
    : jobs_(jobs), registry_(registry), options_(options) {}

template <typename Request, typename Response, typename Handler>
grpc::ServerUnaryReactor* PlannerServiceImpl::unary(grpc::CallbackServerContext* context,
                                                    const char* method,
                                                    const grpc::ByteBuffer* request,
                                                    grpc::ByteBuffer* response, Handler&& handler) {
  return answerUnary<Request, Response>(context, options_.auth, options_.metrics, method,
                                        *request, *response, std::forward<Handler>(handler));
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* PlannerServiceImpl::failedStream(
    const char* method, grpc::Status status) {
  if (options_.metrics != nullptr) options_.metrics->rpcFinished(method, status.error_code());
  return new FailedStream(status);
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* PlannerServiceImpl::startStream(
    grpc::CallbackServerContext* context, std::shared_ptr<Job> job, bool owns_job,
    const char* method) {
  JobStream::Options stream;
  stream.owns_job = owns_job;
  stream.progress_interval = options_.progress_interval;
  stream.metrics = options_.metrics;
  stream.method = method;
  stream.open_streams = &open_streams_;
  stream.handed_over_on_shutdown = options_.store != nullptr;
  return new JobStream(context, jobs_, std::move(job), stream);
}

grpc::Status PlannerServiceImpl::submit(
    const pto::v1::PlanRequest& request,
    std::optional<std::chrono::system_clock::time_point> deadline, std::shared_ptr<Job>& job) {
  ResolvedPlan plan;
  grpc::Status status = guarded([&] {
    return resolvePlanRequest(request, registry_, options_.limits, deadline, plan, &jobs_);
  });
  if (!status.ok()) return status;
  if (options_.store != nullptr) {
    status = options_.store->submitOwned(request, std::move(plan), job);
    if (options_.metrics != nullptr) {
      status.ok() ? options_.metrics->jobSubmitted() : options_.metrics->jobRejected();
    }
    return status;
  }
  job = jobs_.submit(plan.problem, std::move(plan.meta));
  if (job == nullptr) {
    if (options_.metrics != nullptr) options_.metrics->jobRejected();
    if (!jobs_.accepting()) {
      return {grpc::StatusCode::UNAVAILABLE, "the server is shutting down"};
    }
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            "the job queue is full (" + std::to_string(jobs_.queued()) +
                " jobs waiting); retry later"};
  }
  if (options_.metrics != nullptr) options_.metrics->jobSubmitted();
  return grpc::Status::OK;
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* PlannerServiceImpl::Plan(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* bytes) {
  pto::v1::PlanRequest request;
  grpc::Status status = authorizedRequest(options_.auth, *context, *bytes, request);
  std::shared_ptr<Job> job;
  if (status.ok()) {
    // The job lives while the call does: its time budget ends before the call's deadline.
    std::optional<std::chrono::system_clock::time_point> deadline;
    if (context->deadline() != std::chrono::system_clock::time_point::max()) {
      deadline = context->deadline();
    }
    status = submit(request, deadline, job);
  }
  if (!status.ok()) return failedStream("Plan", status);
  return startStream(context, std::move(job), /*owns_job=*/true, "Plan");
}

grpc::ServerUnaryReactor* PlannerServiceImpl::SubmitPlan(grpc::CallbackServerContext* context,
                                                         const grpc::ByteBuffer* request,
                                                         grpc::ByteBuffer* response) {
  return unary<pto::v1::PlanRequest, pto::v1::Job>(
      context, "SubmitPlan", request, response,
      [&](const pto::v1::PlanRequest& plan, pto::v1::Job& reply) {
        // A submitted job outlives the call: the call's deadline does not limit it.
        if (options_.store != nullptr) return submitShared(plan, reply);
        std::shared_ptr<Job> job;
        grpc::Status status = submitOnce(plan, job);
        if (status.ok()) reply = jobToProto(job->snapshot(), false);
        return status;
      });
}

grpc::Status PlannerServiceImpl::submitOnce(const pto::v1::PlanRequest& request,
                                            std::shared_ptr<Job>& job) {
  const std::string& id = request.request_id();
  if (id.empty()) return submit(request, std::nullopt, job);
  checkLength("request_id", id, limits::kMaxRequestIdLength);
  const std::lock_guard<std::mutex> lock(request_ids_mutex_);
  const auto known = request_ids_.find(id);
  if (known != request_ids_.end()) {
    job = jobs_.find(known->second);
    if (job != nullptr) return grpc::Status::OK;
    request_ids_.erase(known);  // the job has left the history
  }
  grpc::Status status = submit(request, std::nullopt, job);
  if (!status.ok()) return status;
  // Forget ids whose jobs have left the history, so the map stays as small as the history.
  if (request_ids_.size() >= kMaxRememberedRequestIds) {
    for (auto it = request_ids_.begin(); it != request_ids_.end();) {
      it = jobs_.find(it->second) == nullptr ? request_ids_.erase(it) : std::next(it);
    }
  }
  request_ids_.emplace(id, job->id());
  return grpc::Status::OK;
}

grpc::Status PlannerServiceImpl::submitShared(const pto::v1::PlanRequest& request,
                                              pto::v1::Job& reply) {
  checkLength("request_id", request.request_id(), limits::kMaxRequestIdLength);
  ResolvedPlan plan;
  grpc::Status status = guarded([&] {
    return resolvePlanRequest(request, registry_, options_.limits, std::nullopt, plan, &jobs_);
  });
  if (status.ok()) status = options_.store->submit(request, plan, reply);
  if (options_.metrics != nullptr) {
    status.ok() ? options_.metrics->jobSubmitted() : options_.metrics->jobRejected();
  }
  return status;
}

grpc::Status PlannerServiceImpl::findJob(const pto::v1::JobRequest& request,
                                         std::shared_ptr<Job>& job, StoredJob* stored) const {
  if (request.job_id().empty()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "job_id: is required"};
  }
  checkLength("job_id", request.job_id(), limits::kMaxJobIdLength);
  if (options_.store != nullptr) {
    job = options_.store->local(request.job_id());
    if (job != nullptr) return grpc::Status::OK;
    if (stored != nullptr) return options_.store->get(request.job_id(), *stored);
  } else {
    job = jobs_.find(request.job_id());
  }
  if (job == nullptr) {
    return {grpc::StatusCode::NOT_FOUND, "job_id: no job '" + clipped(request.job_id()) +
                                             "' (finished jobs are kept for a while)"};
  }
  return grpc::Status::OK;
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* PlannerServiceImpl::WatchJob(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* bytes) {
  pto::v1::JobRequest request;
  grpc::Status status = authorizedRequest(options_.auth, *context, *bytes, request);
  std::shared_ptr<Job> job;
  StoredJob stored;
  if (status.ok()) status = guarded([&] { return findJob(request, job, &stored); });
  if (!status.ok()) return failedStream("WatchJob", status);
  if (job == nullptr) {
    RemoteJobStream::Options stream;
    stream.progress_interval = options_.progress_interval;
    stream.metrics = options_.metrics;
    stream.open_streams = &open_streams_;
    return new RemoteJobStream(*options_.store, std::move(stored), stream);
  }
  return startStream(context, std::move(job), /*owns_job=*/false, "WatchJob");
}

grpc::ServerUnaryReactor* PlannerServiceImpl::CancelJob(grpc::CallbackServerContext* context,
                                                        const grpc::ByteBuffer* request,
                                                        grpc::ByteBuffer* response) {
  return unary<pto::v1::JobRequest, pto::v1::Job>(
      context, "CancelJob", request, response,
      [&](const pto::v1::JobRequest& find, pto::v1::Job& reply) {
    std::shared_ptr<Job> job;
    StoredJob stored;
    grpc::Status status = findJob(find, job, &stored);
    if (!status.ok()) return status;
    if (job == nullptr) return options_.store->cancel(find.job_id(), kCancelWait, reply);
    jobs_.cancel(job->id(), "cancelled by CancelJob");
    // The reply is the state after the cancel: a queued job has ended already, a running one
    // stops within one planner iteration (waited for up to kCancelWait).
    job->waitFinished(kCancelWait);
    reply = jobToProto(job->snapshot(), false);
    return grpc::Status::OK;
  });
}

grpc::ServerUnaryReactor* PlannerServiceImpl::GetJob(grpc::CallbackServerContext* context,
                                                     const grpc::ByteBuffer* request,
                                                     grpc::ByteBuffer* response) {
  return unary<pto::v1::JobRequest, pto::v1::Job>(
      context, "GetJob", request, response,
      [&](const pto::v1::JobRequest& find, pto::v1::Job& reply) {
    std::shared_ptr<Job> job;
    StoredJob stored;
    grpc::Status status = findJob(find, job, &stored);
    if (!status.ok()) return status;
    const bool with_tree = !find.has_include_tree() || find.include_tree();
    if (job != nullptr) {
      reply = jobToProto(job->snapshot(), with_tree);
      return grpc::Status::OK;
    }
    reply = std::move(stored.job);
    if (!with_tree) {
      reply.clear_best();
      if (reply.has_final()) reply.mutable_final()->clear_tree();
    }
    return grpc::Status::OK;
  });
}

grpc::ServerUnaryReactor* PlannerServiceImpl::ListJobs(grpc::CallbackServerContext* context,
                                                       const grpc::ByteBuffer* request,
                                                       grpc::ByteBuffer* response) {
  return unary<pto::v1::ListJobsRequest, pto::v1::ListJobsResponse>(
      context, "ListJobs", request, response,
      [&](const pto::v1::ListJobsRequest& filter, pto::v1::ListJobsResponse& page) {
        return list(filter, page);
      });
}

grpc::ServerUnaryReactor* PlannerServiceImpl::GetServerInfo(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return unary<pto::v1::GetServerInfoRequest, pto::v1::ServerInfo>(
      context, "GetServerInfo", request, response,
      [&](const pto::v1::GetServerInfoRequest& /*ask*/, pto::v1::ServerInfo& info) {
    info = options_.info;
    info.mutable_limits()->set_max_page_size(kMaxJobPageSize);
    return grpc::Status::OK;
  });
}

grpc::Status PlannerServiceImpl::list(const pto::v1::ListJobsRequest& request,
                                      pto::v1::ListJobsResponse& response) const {
  const std::optional<JobState> state = jobStateFromProto(request.state());
  if (request.page_size() < 0 || request.page_size() > kMaxJobPageSize) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "page_size: must be between 0 and " + std::to_string(kMaxJobPageSize) + ", got " +
                std::to_string(request.page_size())};
  }
  const int page_size = request.page_size() == 0 ? kDefaultJobPageSize : request.page_size();
  // The token is the position of the next job in the newest-first listing.
  std::size_t offset = 0;
  const std::string& token = request.page_token();
  checkLength("page_token", token, limits::kMaxPageTokenLength);
  if (!token.empty()) {
    const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), offset);
    if (ec != std::errc() || ptr != token.data() + token.size()) {
      return {grpc::StatusCode::INVALID_ARGUMENT, "page_token: not a token from ListJobs"};
    }
  }
  checkLength("label", request.label(), limits::kMaxLabelLength);
  checkLength("scene_id", request.scene_id(), kMaxSceneIdLength);
  if (options_.store != nullptr) return listShared(request, state, offset, page_size, response);
  std::vector<JobSnapshot> all = jobs_.list(state);
  all.erase(std::remove_if(all.begin(), all.end(),
                           [&](const JobSnapshot& s) { return !listed(s, request); }),
            all.end());
  // A page ends at page_size jobs, or before the one that would take it past half the message
  // limit (whatever the jobs hold, a page always fits; it holds at least one job).
  std::size_t bytes = 0;
  std::size_t next = offset;
  for (; next < all.size() && next < offset + page_size; ++next) {
    pto::v1::Job job = jobToProto(all[next], false);
    bytes += job.ByteSizeLong() + 8;
    if (next > offset && bytes > options_.max_page_bytes) break;
    *response.add_jobs() = std::move(job);
  }
  if (next < all.size()) response.set_next_page_token(std::to_string(next));
  return grpc::Status::OK;
}

}  // namespace pto::server

namespace pto::server {

grpc::Status PlannerServiceImpl::listShared(const pto::v1::ListJobsRequest& request,
                                            std::optional<JobState> state, std::size_t offset,
                                            int page_size,
                                            pto::v1::ListJobsResponse& response) const {
  std::vector<pto::v1::Job> rows;
  bool more = false;
  const JobFilter filter{state, request.label(), request.scene_id()};
  grpc::Status status = options_.store->list(filter, offset, page_size, rows, more);
  if (!status.ok()) return status;
  // The same page bound as the local listing: at most half the message limit, one job at least.
  std::size_t bytes = 0;
  std::size_t next = offset;
  for (pto::v1::Job& job : rows) {
    bytes += job.ByteSizeLong() + 8;
    if (next > offset && bytes > options_.max_page_bytes) {
      more = true;
      break;
    }
    *response.add_jobs() = std::move(job);
    ++next;
  }
  if (more) response.set_next_page_token(std::to_string(next));
  return grpc::Status::OK;
}

}  // namespace pto::server
