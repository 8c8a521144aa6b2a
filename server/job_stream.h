#pragma once

// One server stream of a job's updates (Plan and WatchJob): a ServerWriteReactor fed by the job's
// listener.
//
// The first message is the job's state (PlanState: queued with its position, running, ...), sent
// at once; another follows when a queued job starts. Then the stream never queues: it keeps one write in flight, and when that write completes it sends
// whatever is newest — the latest better tree if one arrived since the last sent, else the final
// message once the job has finished, else fresh progress (at most one per progress_interval). A
// slow or stalled client therefore only ever skips intermediate trees and progress, and the
// planner never waits for it: the listener runs on the planning worker and does no more than
// take a snapshot, convert it and start a write when none is in flight.
//
// Lifetime: gRPC owns the reactor until OnDone; a listener call in progress holds it too
// (StreamLink counts them), and whichever of the two ends last deletes it. No lock is held across
// StartWrite or Finish, whose reactions gRPC may run on the calling thread.
//
// A stream that owns its job (Plan) cancels it when the call is cancelled (by the client, its
// deadline or a disconnect); a watcher's stream (WatchJob) only stops watching.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>

#include <grpcpp/grpcpp.h>

#include "pto/server/job_manager.h"
#include "pto/server/stream_link.h"
#include "pto/v1/planner_service.pb.h"

namespace pto::server {

class Metrics;

class JobStream final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  struct Options {
    bool owns_job = false;
    std::chrono::milliseconds progress_interval{250};
    Metrics* metrics = nullptr;  ///< optional
    const char* method = "WatchJob";  ///< for metrics
    std::atomic<int>* open_streams = nullptr;  ///< optional: counts streams until OnDone
    /// Jobs cancelled by the server's shutdown go on on another replica (a job store hands them
    /// over): such a stream ends UNAVAILABLE instead of sending a cancelled final.
    bool handed_over_on_shutdown = false;
  };

  /// Starts streaming `job` at once (its current best tree first, if any).
  JobStream(grpc::CallbackServerContext* context, JobManager& jobs, std::shared_ptr<Job> job,
            Options options);
  JobStream(const JobStream&) = delete;
  JobStream& operator=(const JobStream&) = delete;

  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  enum class Sent { kNothing, kState, kProgress, kImprovement, kFinal };

  friend class StreamLink<JobStream>;  // deletes the stream
  ~JobStream() override = default;
  /// Sends the newest update, or finishes, unless a write is in flight.
  void pump();
  /// Fills message_ with the job's state when the stream owes one (its first message, and the
  /// job leaving the queue); false when it owes none.
  bool stateMessage(const JobSnapshot& snapshot);
  /// For a stream that owns its job: cancels it, naming the deadline or the client.
  void cancelOwnedJob();

  grpc::CallbackServerContext* const context_;
  JobManager& jobs_;
  const std::shared_ptr<Job> job_;
  const Options options_;
  const std::shared_ptr<StreamLink<JobStream>> link_;
  int listener_ = -1;

  std::mutex mutex_;
  bool in_flight_ = false;      // guarded by mutex_
  bool finishing_ = false;      // Finish called (or about to be)
  bool cancelled_ = false;      // the call is cancelled or broken
  bool final_sent_ = false;
  bool state_sent_ = false;     // the first message (PlanState) has gone
  bool running_sent_ = false;   // a PlanState after the job left the queue has gone
  Sent sending_ = Sent::kNothing;
  std::uint64_t sent_improvements_ = 0;
  std::uint64_t sent_sequence_ = 0;
  std::chrono::steady_clock::time_point last_progress_{};
  pto::v1::PlanUpdate message_;  // written only while no write is in flight
  grpc::ByteBuffer wire_;        // message_ serialized (the service's methods are raw)
};

}  // namespace pto::server
