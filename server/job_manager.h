#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "pto/core/planning/path_tree.h"
#include "pto/core/planning/planner.h"
#include "pto/core/planning/problem.h"

namespace pto::server {

enum class JobState { kQueued, kRunning, kDone, kCancelled, kFailed };

/// What a job was asked to do, for its listing and its final status: the stored scene it runs on
/// (empty for inline scenes) and the server limits that were imposed on its options.
struct JobMetadata {
  std::string label;
  std::string scene_id;
  std::int64_t scene_version = 0;
  /// The server (its per-job limits or the call's deadline) lowered the time budget, the vertex
  /// limit or the memory limit below what was asked: a job stopped by that limit before a
  /// complete tree is reported as timed out rather than incomplete.
  bool server_limited_time = false;
  bool server_limited_graph = false;
  bool server_limited_memory = false;
};

[[nodiscard]] const char* toString(JobState state);
/// Done, cancelled or failed: the job will not change again.
[[nodiscard]] bool isFinal(JobState state);

/// What a watcher of a job sees: the latest state, never a backlog. `sequence` grows with every
/// change, `improvements` with every better tree.
struct JobSnapshot {
  std::string id;
  JobMetadata meta;
  JobState state = JobState::kQueued;
  std::uint64_t sequence = 0;
  std::uint64_t improvements = 0;
  core::PlannerStats progress;
  std::shared_ptr<const core::PathTree> best;  ///< the best tree so far, if any
  double best_elapsed = 0.0;                   ///< planner time at which `best` was found
  std::chrono::system_clock::time_point best_found;  ///< wall-clock time of the same
  std::optional<core::PlanResult> result;      ///< set once the job has finished (without tree)
  std::string message;                         ///< why it failed or was cancelled
  std::chrono::system_clock::time_point submitted, started, finished;

  /// Wall time from start to finish, seconds; 0 for a job that never started.
  [[nodiscard]] double runSeconds() const {
    if (started.time_since_epoch().count() == 0) return 0.0;
    return std::chrono::duration<double>(finished - started).count();
  }
};

/// One planning job: an immutable problem, a cancel flag and the latest snapshot. Shared between
/// the worker that runs it and any number of watchers.
class Job {
 public:
  using Listener = std::function<void()>;

  Job(std::string id, JobMetadata meta, std::shared_ptr<const core::Problem> problem);
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;

  [[nodiscard]] const std::string& id() const { return id_; }
  /// The problem it plans (immutable; for views of its scene).
  [[nodiscard]] const std::shared_ptr<const core::Problem>& problem() const { return problem_; }
  [[nodiscard]] JobSnapshot snapshot() const;
  /// Asks the job to stop; a running planner sees it at its next iteration.
  void cancel(std::string reason);
  [[nodiscard]] bool cancelRequested() const { return cancel_.load(); }
  [[nodiscard]] bool finished() const;
  /// Blocks until the job has finished or the timeout passed; true when finished.
  bool waitFinished(std::chrono::milliseconds timeout) const;

  /// Calls `listener` (on the worker's thread, so it must not block) after every change until
  /// the returned id is removed. Listeners pull snapshot() themselves: a slow one only ever sees
  /// the latest state, and never slows planning.
  int addListener(Listener listener);
  void removeListener(int id);

 private:
  friend class JobManager;
  template <typename F>
  void update(F&& change);

  const std::string id_;
  const std::shared_ptr<const core::Problem> problem_;
  std::atomic<bool> cancel_{false};
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  JobSnapshot snapshot_;
  std::map<int, Listener> listeners_;
  int next_listener_ = 0;
};

/// Runs jobs on its own worker threads, never on the caller's: submit() returns at once. At most
/// `max_queued` jobs wait; more are refused. Finished jobs are kept (up to `max_finished`) so
/// that GetJob and WatchJob still answer after the end.
class JobManager {
 public:
  struct Options {
    int workers = 2;
    std::size_t max_queued = 64;
    std::size_t max_finished = 1000;
    /// Progress listeners are called at most this often per job (improvements always).
    std::chrono::milliseconds progress_interval{200};
    /// Called once per job as it reaches a final state, on the thread that finished it (a worker,
    /// or the canceller of a queued job). Must not block; for metrics.
    std::function<void(const JobSnapshot&)> on_finished;
  };

  explicit JobManager(Options options);
  /// Cancels every job and joins the workers.
  ~JobManager();
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  /// The new job, or nullptr when the queue is full.
  [[nodiscard]] std::shared_ptr<Job> submit(std::shared_ptr<const core::Problem> problem,
                                            JobMetadata meta);
  [[nodiscard]] std::shared_ptr<Job> submit(std::shared_ptr<const core::Problem> problem,
                                            std::string label = {}) {
    JobMetadata meta;
    meta.label = std::move(label);
    return submit(std::move(problem), std::move(meta));
  }
  [[nodiscard]] std::shared_ptr<Job> find(const std::string& id) const;
  /// False when no such job exists.
  bool cancel(const std::string& id, std::string reason = "cancelled");
  /// Snapshots of all known jobs, newest first, optionally of one state.
  [[nodiscard]] std::vector<JobSnapshot> list(std::optional<JobState> state = std::nullopt) const;
  /// Stops accepting jobs; lets running and queued jobs finish until `grace` has passed, then
  /// cancels what is left and waits for the workers.
  void shutdown(std::chrono::milliseconds grace);

  /// False once shutdown() has begun.
  [[nodiscard]] bool accepting() const;
  [[nodiscard]] std::size_t queued() const;
  [[nodiscard]] std::size_t running() const;

 private:
  void workerLoop();
  void run(const std::shared_ptr<Job>& job);
  void finished(const std::shared_ptr<Job>& job);

  const Options options_;
  mutable std::mutex mutex_;
  std::condition_variable work_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::deque<std::string> finished_order_;
  std::size_t running_ = 0;
  bool stopping_ = false;
  bool accepting_ = true;
  std::uint64_t next_id_ = 1;
  std::vector<std::thread> workers_;
};

}  // namespace pto::server
