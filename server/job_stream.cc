#include "pto/server/job_stream.h"

#include <utility>

#include "pto/server/job_conversion.h"
#include "pto/server/metrics.h"
#include "pto/server/wire_call.h"

namespace pto::server {

JobStream::JobStream(grpc::CallbackServerContext* context, JobManager& jobs,
                     std::shared_ptr<Job> job, Options options)
    : context_(context),
      jobs_(jobs),
      job_(std::move(job)),
      options_(options),
      link_(std::make_shared<StreamLink<JobStream>>(this)) {
  if (options_.metrics != nullptr) options_.metrics->streamOpened();
  if (options_.open_streams != nullptr) ++*options_.open_streams;
  listener_ = job_->addListener(
      [link = link_] { link->call([](JobStream& stream) { stream.pump(); }); });
  pump();
}

void JobStream::pump() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (finishing_ || in_flight_) return;
  if (cancelled_) {
    finishing_ = true;
    lock.unlock();
    if (options_.metrics != nullptr) options_.metrics->rpcFinished(options_.method, grpc::CANCELLED);
    Finish(grpc::Status(grpc::StatusCode::CANCELLED, "the call was cancelled"));
    return;
  }
  const JobSnapshot snapshot = job_->snapshot();
  message_.Clear();
  message_.set_job_id(snapshot.id);
  const auto now = std::chrono::steady_clock::now();
  if (stateMessage(snapshot)) {
    sending_ = Sent::kState;
  } else if (snapshot.best && snapshot.improvements > sent_improvements_) {
    *message_.mutable_improvement() = improvementToProto(snapshot);
    sent_improvements_ = snapshot.improvements;
    sent_sequence_ = snapshot.sequence;
    sending_ = Sent::kImprovement;
  } else if (isFinal(snapshot.state)) {
    if (options_.handed_over_on_shutdown && snapshot.state == JobState::kCancelled &&
        snapshot.message == kShutdownReason) {
      finishing_ = true;
      lock.unlock();
      if (options_.metrics != nullptr) {
        options_.metrics->rpcFinished(options_.method, grpc::UNAVAILABLE);
      }
      Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                          "the server is shutting down; the job goes on on another replica "
                          "(WatchJob it there)"));
      return;
    }
    if (final_sent_) {
      finishing_ = true;
      lock.unlock();
      if (options_.metrics != nullptr) options_.metrics->rpcFinished(options_.method, grpc::OK);
      Finish(grpc::Status::OK);
      return;
    }
    pto::v1::PlanFinal final = finalToProto(snapshot);
    *message_.mutable_final() = std::move(final);
    final_sent_ = true;
    sent_sequence_ = snapshot.sequence;
    sending_ = Sent::kFinal;
  } else if (snapshot.sequence > sent_sequence_ &&
             now - last_progress_ >= options_.progress_interval) {
    *message_.mutable_progress() = progressToProto(snapshot.progress);
    sent_sequence_ = snapshot.sequence;
    last_progress_ = now;
    sending_ = Sent::kProgress;
  } else {
    return;
  }
  in_flight_ = true;
  lock.unlock();
  toWire(message_, wire_);
  StartWrite(&wire_);
}

bool JobStream::stateMessage(const JobSnapshot& snapshot) {
  const bool queued = snapshot.state == JobState::kQueued;
  if (state_sent_ && (running_sent_ || queued || isFinal(snapshot.state))) return false;
  pto::v1::PlanState& state = *message_.mutable_state();
  state.set_state(jobStateToProto(snapshot.state));
  if (queued) state.set_queue_position(static_cast<std::uint32_t>(jobs_.queuePosition(snapshot.id)));
  if (!queued) running_sent_ = true;
  state_sent_ = true;
  return true;
}

void JobStream::OnWriteDone(bool ok) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    in_flight_ = false;
    if (!ok) cancelled_ = true;  // the stream is broken: the client is gone
    if (ok && sending_ == Sent::kImprovement && options_.metrics != nullptr) {
      options_.metrics->improvementSent();
    }
    sending_ = Sent::kNothing;
  }
  if (!ok) cancelOwnedJob();
  pump();
}

void JobStream::OnCancel() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    cancelled_ = true;
  }
  cancelOwnedJob();
  pump();
}

void JobStream::cancelOwnedJob() {
  if (!options_.owns_job) return;
  // A failed write and OnCancel both mean the call is over; the first reason given is kept.
  const bool deadline = std::chrono::system_clock::now() >= context_->deadline();
  jobs_.cancel(job_->id(), deadline ? "the call's deadline passed" : "the client cancelled the call");
}

void JobStream::OnDone() {
  const bool last = link_->close();
  job_->removeListener(listener_);
  if (options_.metrics != nullptr) options_.metrics->streamClosed();
  if (options_.open_streams != nullptr) --*options_.open_streams;
  if (last) delete this;
}

}  // namespace pto::server
