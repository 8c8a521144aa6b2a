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
#include "pto/server/roadmap_cache.h"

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
  /// The time budget was fitted to the Plan call's deadline (so the deadline stopped the job).
  bool deadline_limited_time = false;
  /// SHA-256 of the scene as stored or sent inline (Job.scene_digest).
  std::string scene_digest;
  /// The deadline of the Plan call that owns the job, if any: the worker fits the time budget to
  /// it when the job starts, and a job still queued when it comes too close ends TIMED_OUT.
  std::optional<std::chrono::system_clock::time_point> deadline;
  /// The job's key in the roadmap cache (RoadmapCache): empty for a cold job (an inline scene,
  /// or planner option roadmap_cache OFF).
  std::string roadmap_key;
};

/// How long the final message may take to reach the client, at most: a job running to a call's
/// deadline stops planning this long before it (or a quarter of the time left, if less).
inline constexpr double kFinalMessageSeconds = 0.25;

/// Seconds a job may plan from now and still send its final message before `deadline`.
[[nodiscard]] double plannableSeconds(std::chrono::system_clock::time_point deadline);

/// Approximate heap bytes of a path tree (its nodes, paths, trajectories and names).
[[nodiscard]] std::size_t approximateBytes(const core::PathTree& tree);

/// Why shutdown() cancels the jobs left after its grace period (a job store hands such jobs to
/// another replica instead of recording them as cancelled).
inline constexpr const char* kShutdownReason = "the server is shutting down";

/// A job that reaches a worker with less plannable time than this before its call's deadline
/// ends TIMED_OUT at once, without planning.
inline constexpr double kMinPlanningSeconds = 0.1;
/// A job still queued this close to its call's deadline ends TIMED_OUT, so that its final
/// message reaches the client before the deadline.
inline constexpr std::chrono::milliseconds kQueuedExpiry{200};

[[nodiscard]] const char* toString(JobState state);
/// A value for a key=value log line: bare when it is a plain word, quoted and escaped otherwise.
[[nodiscard]] std::string logValue(const std::string& value);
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
  /// A finished job whose best tree the history dropped to stay within its memory bound.
  bool tree_dropped = false;
  double best_elapsed = 0.0;                   ///< planner time at which `best` was found
  std::chrono::system_clock::time_point best_found;  ///< wall-clock time of the same
  std::optional<core::PlanResult> result;      ///< set once the job has finished (without tree)
  std::string message;                         ///< why it failed or was cancelled
  std::chrono::system_clock::time_point submitted, started, finished;
  /// The time budget the planner got when the job started, after the server's cap and the
  /// call's deadline; 0 for no limit (or a job that never started).
  double time_budget = 0.0;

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
  const std::optional<std::chrono::system_clock::time_point> deadline_;
  const std::string roadmap_key_;  ///< JobMetadata::roadmap_key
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
    /// Finished jobs' best trees kept, in all, bytes (0: no bound). Past it the trees of the oldest
    /// finished jobs are dropped first (their records stay, with `tree_dropped`); past
    /// max_finished the oldest records go too.
    std::size_t max_finished_tree_bytes = std::size_t{256} << 20;
    /// Progress listeners are called at most this often per job (improvements always).
    std::chrono::milliseconds progress_interval{200};
    /// Called once per job as it reaches a final state, on the thread that finished it (a worker,
    /// or the canceller of a queued job). Must not block; for metrics.
    std::function<void(const JobSnapshot&)> on_finished;
    /// Jobs with a roadmap_key start from the roadmap cached under it and offer theirs back when
    /// they end; null: every job is cold.
    std::shared_ptr<RoadmapCache> roadmap_cache;
  };

  explicit JobManager(Options options);
  /// Cancels every job and joins the workers.
  ~JobManager();
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  /// The new job, or nullptr when the queue is full. `id` names it (a job store's id, unique
  /// across replicas; postgres_job_store.h); empty: the manager makes one.
  [[nodiscard]] std::shared_ptr<Job> submit(std::shared_ptr<const core::Problem> problem,
                                            JobMetadata meta, std::string id = {});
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
  /// 1 for the next job to start, 2 for the one after it, ...; 0 when `id` is not queued.
  [[nodiscard]] std::size_t queuePosition(const std::string& id) const;

 private:
  void workerLoop();
  void run(const std::shared_ptr<Job>& job);
  void finished(const std::shared_ptr<Job>& job);
  /// Adds `job` to the history and bounds it by count and by the memory of the trees it keeps
  /// (mutex_ held); returns the jobs whose trees are to be dropped.
  std::vector<std::shared_ptr<Job>> trimHistory(const std::shared_ptr<Job>& job);
  /// Runs on its own thread: ends queued jobs whose call's deadline has come too close.
  void deadlineLoop();
  /// Ends a job that never planned as TIMED_OUT (done, stopped by the server's time limit).
  static void timeOut(Job& job, const std::string& why);
  /// The planner's time budget for a job starting now; false when its deadline leaves too little.
  static bool fitToDeadline(Job& job, core::Planner& planner);
  /// Where a job's roadmap came from: the cache entry's generation (RoadmapCache::Start, for
  /// offerToCache) and whether it was an earlier version's, rebased as the job replays it.
  struct CacheStart {
    std::uint64_t generation = 0;
    bool rebased = false;
  };
  /// The roadmap cache's entry for the job, if it has one: the planner starts from it (and
  /// inserts the entry's extra configurations after it). On a miss RoadmapCache::start may first
  /// read diffs from the scene registry and roadmap files, here on the job's worker.
  CacheStart startFromCache(const Job& job, core::Planner& planner) const;
  /// After a job's final: replays (rebases) what it left of an earlier version's roadmap, then
  /// offers the whole roadmap.
  void finishReplay(const Job& job, core::Planner& planner, std::uint64_t generation) const;
  /// Counts the job's rebase (if it was rebased) in the cache's stats and logs it.
  void noteRebase(const Job& job, const core::Planner& planner) const;
  /// Gives the planner's roadmap to the cache (RoadmapCache::offer), or merges its own vertices
  /// into the entry (RoadmapCache::extend) when it may not replace it.
  void offerToCache(const Job& job, const core::Planner& planner, std::uint64_t generation) const;

  const Options options_;
  mutable std::mutex mutex_;
  std::condition_variable work_;
  std::condition_variable deadlines_;  ///< wakes deadlineLoop: a new job, or stopping
  std::deque<std::shared_ptr<Job>> queue_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::deque<std::string> finished_order_;
  /// Finished jobs still holding their trees, oldest first, with the trees' approximate bytes.
  std::deque<std::pair<std::shared_ptr<Job>, std::size_t>> kept_trees_;
  std::size_t kept_tree_bytes_ = 0;
  std::size_t running_ = 0;
  bool stopping_ = false;
  bool accepting_ = true;
  std::uint64_t next_id_ = 1;
  std::vector<std::thread> workers_;
  std::thread deadline_thread_;
};

}  // namespace pto::server
