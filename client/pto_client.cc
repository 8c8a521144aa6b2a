#include "pto/client/pto_client.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"

namespace pto::client {

using std::chrono::milliseconds;
using std::chrono::system_clock;

PtoClient::PtoClient(ConnectionOptions options)
    : PtoClient(makeChannel(options), options) {}

PtoClient::PtoClient(std::shared_ptr<grpc::Channel> channel, ConnectionOptions options)
    : options_(std::move(options)),
      channel_(std::move(channel)),
      scenes_(pto::v1::SceneService::NewStub(channel_)),
      planner_(pto::v1::PlannerService::NewStub(channel_)) {}

void PtoClient::prepare(grpc::ClientContext& context, std::optional<milliseconds> timeout,
                        std::optional<system_clock::time_point> deadline) const {
  if (deadline) {
    context.set_deadline(*deadline);
  } else {
    context.set_deadline(system_clock::now() + timeout.value_or(options_.default_timeout));
  }
  if (!options_.token.empty()) context.AddMetadata("authorization", "Bearer " + options_.token);
}

template <typename Call>
grpc::Status PtoClient::retrying(std::optional<milliseconds> timeout, Call&& call) const {
  const auto deadline = system_clock::now() + timeout.value_or(options_.default_timeout);
  milliseconds backoff = options_.initial_backoff;
  for (int attempt = 0;; ++attempt) {
    grpc::ClientContext context;
    prepare(context, std::nullopt, deadline);
    grpc::Status status = call(context);
    if (status.error_code() != grpc::StatusCode::UNAVAILABLE || attempt >= options_.max_retries ||
        system_clock::now() + backoff >= deadline) {
      return status;
    }
    std::this_thread::sleep_for(backoff);
    backoff *= 2;
  }
}

grpc::Status PtoClient::putScene(const std::string& id, const pto::v1::Scene& scene,
                                 pto::v1::SceneInfo* info, std::optional<milliseconds> timeout) {
  pto::v1::PutSceneRequest request;
  request.set_scene_id(id);
  *request.mutable_scene() = scene;
  pto::v1::SceneInfo ignored;
  grpc::ClientContext context;
  prepare(context, timeout);
  return scenes_->PutScene(&context, request, info != nullptr ? info : &ignored);
}

grpc::Status PtoClient::getScene(const std::string& id, std::int64_t version,
                                 pto::v1::GetSceneResponse* response,
                                 std::optional<milliseconds> timeout) {
  pto::v1::GetSceneRequest request;
  request.set_scene_id(id);
  request.set_version(version);
  return retrying(timeout, [&](grpc::ClientContext& context) {
    return scenes_->GetScene(&context, request, response);
  });
}

grpc::Status PtoClient::listScenes(std::vector<pto::v1::SceneInfo>* scenes,
                                   std::optional<milliseconds> timeout) {
  scenes->clear();
  pto::v1::ListScenesRequest request;
  while (true) {
    pto::v1::ListScenesResponse page;
    const grpc::Status status = retrying(timeout, [&](grpc::ClientContext& context) {
      return scenes_->ListScenes(&context, request, &page);
    });
    if (!status.ok()) return status;
    scenes->insert(scenes->end(), page.scenes().begin(), page.scenes().end());
    if (page.next_page_token().empty()) return grpc::Status::OK;
    request.set_page_token(page.next_page_token());
  }
}

grpc::Status PtoClient::deleteScene(const std::string& id, pto::v1::DeleteSceneResponse* response,
                                    std::optional<milliseconds> timeout) {
  pto::v1::DeleteSceneRequest request;
  request.set_scene_id(id);
  pto::v1::DeleteSceneResponse ignored;
  return retrying(timeout, [&](grpc::ClientContext& context) {
    return scenes_->DeleteScene(&context, request, response != nullptr ? response : &ignored);
  });
}

grpc::Status PtoClient::readStream(grpc::ClientContext& context,
                                   grpc::ClientReaderInterface<pto::v1::PlanUpdate>& reader,
                                   const UpdateCallback& on_update,
                                   pto::v1::PlanFinal* final) const {
  pto::v1::PlanUpdate update;
  bool stopped = false;
  bool got_final = false;
  while (reader.Read(&update)) {
    if (update.has_final()) {
      got_final = true;
      if (final != nullptr) *final = update.final();
    }
    if (!stopped && on_update && !on_update(update)) {
      stopped = true;
      context.TryCancel();
    }
  }
  grpc::Status status = reader.Finish();
  if (status.ok() && !got_final) {
    return {grpc::StatusCode::INTERNAL, "the stream ended without a final message"};
  }
  return status;
}

grpc::Status PtoClient::plan(const pto::v1::PlanRequest& request, const UpdateCallback& on_update,
                             pto::v1::PlanFinal* final, std::optional<milliseconds> timeout) {
  grpc::ClientContext context;
  if (timeout) {
    prepare(context, timeout);
  } else if (request.overrides().has_time_budget() &&
             std::isfinite(request.overrides().time_budget()) &&
             request.overrides().time_budget() > 0 && request.overrides().time_budget() < 1e6) {
    const auto budget = milliseconds(static_cast<long long>(request.overrides().time_budget() * 1000));
    prepare(context, budget + options_.default_timeout);
  } else {
    prepare(context, std::nullopt, system_clock::time_point::max());
  }
  std::string job_id;
  const UpdateCallback noting = [&](const pto::v1::PlanUpdate& update) {
    if (job_id.empty()) job_id = update.job_id();
    return on_update(update);
  };
  auto reader = planner_->Plan(&context, request);
  const grpc::Status status = readStream(context, *reader, noting, final);
  if (status.error_code() != grpc::StatusCode::UNAVAILABLE || job_id.empty()) return status;
  // The server serving the call went away. Replicas that share jobs (pto-server --database-url)
  // run the job again on another one: follow it there, within what is left of the deadline.
  std::optional<milliseconds> left;
  if (context.deadline() != system_clock::time_point::max()) {
    left = std::chrono::duration_cast<milliseconds>(context.deadline() - system_clock::now());
    if (left->count() <= 0) return status;
  }
  const grpc::Status watched = watchJob(job_id, on_update, final, left);
  return watched.ok() ? watched : status;
}

grpc::Status PtoClient::submitPlan(const pto::v1::PlanRequest& request, pto::v1::Job* job,
                                   std::optional<milliseconds> timeout) {
  grpc::ClientContext context;
  prepare(context, timeout);
  return planner_->SubmitPlan(&context, request, job);
}

grpc::Status PtoClient::watchJob(const std::string& job_id, const UpdateCallback& on_update,
                                 pto::v1::PlanFinal* final, std::optional<milliseconds> timeout) {
  grpc::ClientContext context;
  if (timeout) {
    prepare(context, timeout);
  } else {
    prepare(context, std::nullopt, system_clock::time_point::max());
  }
  pto::v1::JobRequest request;
  request.set_job_id(job_id);
  auto reader = planner_->WatchJob(&context, request);
  return readStream(context, *reader, on_update, final);
}

grpc::Status PtoClient::cancelJob(const std::string& job_id, pto::v1::Job* job,
                                  std::optional<milliseconds> timeout) {
  pto::v1::JobRequest request;
  request.set_job_id(job_id);
  return retrying(timeout, [&](grpc::ClientContext& context) {
    return planner_->CancelJob(&context, request, job);
  });
}

grpc::Status PtoClient::getJob(const std::string& job_id, pto::v1::Job* job,
                               std::optional<milliseconds> timeout, bool include_tree) {
  pto::v1::JobRequest request;
  request.set_job_id(job_id);
  if (!include_tree) request.set_include_tree(false);
  return retrying(timeout, [&](grpc::ClientContext& context) {
    return planner_->GetJob(&context, request, job);
  });
}

grpc::Status PtoClient::serverInfo(pto::v1::ServerInfo* info, std::optional<milliseconds> timeout) {
  const pto::v1::GetServerInfoRequest request;
  return retrying(timeout, [&](grpc::ClientContext& context) {
    return planner_->GetServerInfo(&context, request, info);
  });
}

grpc::Status PtoClient::listJobs(pto::v1::JobState state, std::vector<pto::v1::Job>* jobs,
                                 std::optional<milliseconds> timeout) {
  pto::v1::ListJobsRequest filter;
  filter.set_state(state);
  return listJobs(filter, jobs, timeout);
}

grpc::Status PtoClient::listJobs(const pto::v1::ListJobsRequest& filter,
                                 std::vector<pto::v1::Job>* jobs,
                                 std::optional<milliseconds> timeout) {
  jobs->clear();
  pto::v1::ListJobsRequest request = filter;
  request.clear_page_token();
  request.set_page_size(1000);
  while (true) {
    pto::v1::ListJobsResponse page;
    const grpc::Status status = retrying(timeout, [&](grpc::ClientContext& context) {
      return planner_->ListJobs(&context, request, &page);
    });
    if (!status.ok()) return status;
    jobs->insert(jobs->end(), page.jobs().begin(), page.jobs().end());
    if (page.next_page_token().empty()) return grpc::Status::OK;
    request.set_page_token(page.next_page_token());
  }
}

grpc::Status PtoClient::health(bool* serving, std::optional<milliseconds> timeout) {
  auto stub = grpc::health::v1::Health::NewStub(channel_);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = retrying(timeout, [&](grpc::ClientContext& context) {
    return stub->Check(&context, grpc::health::v1::HealthCheckRequest{}, &response);
  });
  *serving = status.ok() && response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  return status;
}

}  // namespace pto::client
