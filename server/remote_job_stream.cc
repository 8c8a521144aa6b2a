#include "pto/server/remote_job_stream.h"

#include <utility>

#include "pto/server/metrics.h"
#include "pto/server/wire_call.h"

namespace pto::server {

RemoteJobStream::RemoteJobStream(PostgresJobStore& store, StoredJob first, Options options)
    : store_(store),
      id_(first.job.job_id()),
      options_(options),
      link_(std::make_shared<StreamLink<RemoteJobStream>>(this)),
      latest_(std::make_shared<const StoredJob>(std::move(first))) {
  if (options_.metrics != nullptr) options_.metrics->streamOpened();
  if (options_.open_streams != nullptr) ++*options_.open_streams;
  watch_ = store_.watch(id_, [link = link_](std::shared_ptr<const StoredJob> row) {
    link->call([&row](RemoteJobStream& stream) { stream.update(std::move(row)); });
  });
  pump();
}

void RemoteJobStream::update(std::shared_ptr<const StoredJob> row) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    // Rows only move forward; an older read (a refresh racing a notification) is dropped.
    if (row == nullptr || latest_ == nullptr || row->sequence >= latest_->sequence) {
      latest_ = std::move(row);
    }
  }
  pump();
}

void RemoteJobStream::finish(std::unique_lock<std::mutex>& lock, const grpc::Status& status) {
  finishing_ = true;
  lock.unlock();
  if (options_.metrics != nullptr) options_.metrics->rpcFinished("WatchJob", status.error_code());
  Finish(status);
}

void RemoteJobStream::pump() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (finishing_ || in_flight_) return;
  if (cancelled_) {
    finish(lock, grpc::Status(grpc::StatusCode::CANCELLED, "the call was cancelled"));
    return;
  }
  if (latest_ == nullptr) {
    finish(lock, grpc::Status(grpc::StatusCode::UNAVAILABLE,
                              "this replica is stopping; WatchJob again on another replica"));
    return;
  }
  const std::shared_ptr<const StoredJob> row = latest_;
  if (final_sent_) {
    finish(lock, grpc::Status::OK);
    return;
  }
  if (!nextMessage(*row)) return;
  in_flight_ = true;
  lock.unlock();
  toWire(message_, wire_);
  StartWrite(&wire_);
}

bool RemoteJobStream::nextMessage(const StoredJob& row) {
  message_.Clear();
  message_.set_job_id(id_);
  const pto::v1::Job& job = row.job;
  const bool queued = job.state() == pto::v1::JOB_STATE_QUEUED;
  const auto now = std::chrono::steady_clock::now();
  if (!state_sent_ || (!running_sent_ && !queued && !row.finished())) {
    message_.mutable_state()->set_state(job.state());
    if (queued) message_.mutable_state()->set_queue_position(row.queue_position);
    if (!queued) running_sent_ = true;
    state_sent_ = true;
  } else if (job.has_best() && row.improvements > sent_improvements_) {
    *message_.mutable_improvement() = job.best();
    sent_improvements_ = row.improvements;
    sent_sequence_ = row.sequence;
  } else if (row.finished()) {
    *message_.mutable_final() = job.final();
    final_sent_ = true;
  } else if (row.sequence > sent_sequence_ && now - last_progress_ >= options_.progress_interval) {
    *message_.mutable_progress() = job.progress();
    sent_sequence_ = row.sequence;
    last_progress_ = now;
  } else {
    return false;
  }
  return true;
}

void RemoteJobStream::OnWriteDone(bool ok) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    in_flight_ = false;
    if (!ok) cancelled_ = true;
  }
  pump();
}

void RemoteJobStream::OnCancel() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    cancelled_ = true;
  }
  pump();
}

void RemoteJobStream::OnDone() {
  const bool last = link_->close();
  store_.unwatch(id_, watch_);
  if (options_.metrics != nullptr) options_.metrics->streamClosed();
  if (options_.open_streams != nullptr) --*options_.open_streams;
  if (last) delete this;
}

}  // namespace pto::server
