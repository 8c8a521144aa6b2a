#include "pto/server/web/job_event_stream.h"

#include <google/protobuf/util/json_util.h>

#include "pto/server/job_conversion.h"

namespace pto::server {

std::string toWebJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  std::string text;
  (void)google::protobuf::util::MessageToJsonString(message, &text, options);
  return text;
}

namespace {

std::string sseEvent(const char* name, const google::protobuf::Message& message) {
  return std::string("event: ") + name + "\ndata: " + toWebJson(message) + "\n\n";
}

std::string improvementEvent(const JobSnapshot& s) {
  pto::v1::PlanUpdate update;
  update.set_job_id(s.id);
  *update.mutable_improvement() = improvementToProto(s);
  return sseEvent("update", update);
}

}  // namespace

std::shared_ptr<const std::string> SharedImprovementEvents::get(const JobSnapshot& s) {
  // Converted under the lock: the streams of a job all wake at the same better tree, and the
  // first converts it while the others wait for its text. Only web threads ever wait here.
  const std::lock_guard<std::mutex> lock(mutex_);
  Entry& entry = entries_[s.id];
  if (entry.text == nullptr || entry.improvements != s.improvements) {
    entry.improvements = s.improvements;
    entry.text = std::make_shared<const std::string>(improvementEvent(s));
  }
  entry.used = ++clock_;
  std::shared_ptr<const std::string> text = entry.text;
  while (entries_.size() > capacity_) {
    auto oldest = entries_.begin();
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->second.used < oldest->second.used) oldest = it;
    }
    entries_.erase(oldest);
  }
  return text;
}

JobEventStream::JobEventStream(std::shared_ptr<Job> job, Options options)
    : job_(std::move(job)), options_(options), signal_(std::make_shared<Signal>()) {
  // Runs on the planning worker: a flag and a wake-up, nothing else.
  listener_ = job_->addListener([signal = signal_] {
    {
      const std::lock_guard<std::mutex> lock(signal->mutex);
      signal->dirty = true;
    }
    signal->changed.notify_one();
  });
}

JobEventStream::~JobEventStream() { job_->removeListener(listener_); }

std::string JobEventStream::next(std::chrono::milliseconds wait) {
  if (final_sent_) return {};
  const auto now = std::chrono::steady_clock::now();
  if (progress_pending_) {
    const auto due = last_progress_ + options_.progress_interval;
    wait = std::min(wait, std::chrono::duration_cast<std::chrono::milliseconds>(
                              std::max(due - now, std::chrono::steady_clock::duration::zero())));
  }
  {
    std::unique_lock<std::mutex> lock(signal_->mutex);
    signal_->changed.wait_for(lock, wait, [&] { return signal_->dirty; });
    signal_->dirty = false;
  }
  std::string events = eventsFor(job_->snapshot());
  const auto after = std::chrono::steady_clock::now();
  if (!events.empty()) {
    last_write_ = after;
  } else if (after - last_write_ >= options_.keep_alive) {
    last_write_ = after;
    events = ": keep-alive\n\n";
  }
  return events;
}

std::string JobEventStream::eventsFor(const JobSnapshot& s) {
  std::string out;
  if (!state_sent_ || s.state != sent_state_) {
    state_sent_ = true;
    sent_state_ = s.state;
    out += sseEvent("job", jobToProto(s, /*with_best=*/false));
  }
  if (s.best != nullptr && s.improvements != sent_improvements_) {
    sent_improvements_ = s.improvements;
    out += options_.shared != nullptr ? *options_.shared->get(s) : improvementEvent(s);
  }
  pto::v1::PlanUpdate update;
  update.set_job_id(s.id);
  if (isFinal(s.state)) {
    pto::v1::PlanFinal final = finalToProto(s);
    final.clear_tree();  // the page has it from the last improvement
    *update.mutable_final() = std::move(final);
    out += sseEvent("update", update);
    final_sent_ = true;
    return out;
  }
  if (s.sequence != sent_sequence_) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_progress_ >= options_.progress_interval) {
      sent_sequence_ = s.sequence;
      last_progress_ = now;
      progress_pending_ = false;
      *update.mutable_progress() = progressToProto(s.progress);
      out += sseEvent("update", update);
    } else {
      progress_pending_ = true;
    }
  }
  return out;
}

}  // namespace pto::server
