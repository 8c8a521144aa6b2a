#pragma once

// One browser's live view of a job (GET /api/jobs/JOB_ID/events): the job's changes as
// Server-Sent Events, fed by the same job listener the gRPC streams use (job_stream.h), and with
// the same rule: nothing is queued, every event is built from the newest snapshot.
//
// The listener (on the planning worker) only sets a flag and wakes the connection's thread; the
// connection's thread takes the snapshot, converts it and writes. A slow or stalled browser
// therefore only skips intermediate trees and progress (it holds at most one pending "something
// changed" flag), and the planner never waits for it.
//
// Events, each a proto document in the JSON mapping (field names as in the .proto, like the CLI
// writes them), one per SSE message:
//   event: job      data: pto.v1.Job without its tree (on every state change; first)
//   event: update   data: pto.v1.PlanUpdate (improvement: each better tree; progress: at most one
//                   per progress interval; final: once, without the tree, then the stream ends)
// and an SSE comment (": keep-alive") after `keep_alive` without events, so that a closed
// connection is noticed.
//
// Thread safety: next() and finished() are called from one thread (the connection's).

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <google/protobuf/message.h>

#include "pto/server/job_manager.h"

namespace pto::server {

/// The improvement event (tree included) of each job's latest better tree, converted once and
/// shared by every stream of that job: N open pages cost one conversion per tree, not N. Holds
/// the newest `capacity` jobs' events. Thread safe.
class SharedImprovementEvents {
 public:
  explicit SharedImprovementEvents(std::size_t capacity = 64) : capacity_(capacity) {}
  /// The SSE text of the snapshot's improvement (which it must have).
  [[nodiscard]] std::shared_ptr<const std::string> get(const JobSnapshot& snapshot);

 private:
  struct Entry {
    std::uint64_t improvements = 0;
    std::shared_ptr<const std::string> text;
    std::uint64_t used = 0;
  };
  const std::size_t capacity_;
  std::mutex mutex_;
  std::map<std::string, Entry> entries_;  ///< by job id
  std::uint64_t clock_ = 0;
};

class JobEventStream {
 public:
  struct Options {
    std::chrono::milliseconds progress_interval{250};
    std::chrono::milliseconds keep_alive{5000};
    SharedImprovementEvents* shared = nullptr;  ///< optional; must outlive the stream
  };

  JobEventStream(std::shared_ptr<Job> job, Options options);
  /// Stops listening to the job.
  ~JobEventStream();
  JobEventStream(const JobEventStream&) = delete;
  JobEventStream& operator=(const JobEventStream&) = delete;

  /// Waits up to `wait` for a change and returns the SSE text to write: the events due now, a
  /// keep-alive comment, or "" when there is nothing to write yet.
  [[nodiscard]] std::string next(std::chrono::milliseconds wait);
  /// True once the final update has been returned by next().
  [[nodiscard]] bool finished() const { return final_sent_; }

 private:
  /// Shared with the listener, which may still run after this stream is gone.
  struct Signal {
    std::mutex mutex;
    std::condition_variable changed;
    bool dirty = true;
  };

  std::string eventsFor(const JobSnapshot& snapshot);

  const std::shared_ptr<Job> job_;
  const Options options_;
  const std::shared_ptr<Signal> signal_;
  int listener_ = -1;

  bool final_sent_ = false;
  bool state_sent_ = false;
  JobState sent_state_ = JobState::kQueued;
  std::uint64_t sent_improvements_ = 0;
  std::uint64_t sent_sequence_ = 0;
  bool progress_pending_ = false;
  std::chrono::steady_clock::time_point last_progress_{};
  std::chrono::steady_clock::time_point last_write_ = std::chrono::steady_clock::now();
};

/// A message in the proto JSON mapping as the CLI writes it (field names as in the .proto), on
/// one line.
[[nodiscard]] std::string toWebJson(const google::protobuf::Message& message);

}  // namespace pto::server
