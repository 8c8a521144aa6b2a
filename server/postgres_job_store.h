#pragma once

// The job queue that replicas share (pto-server --database-url): jobs as rows of pto_jobs in
// PostgreSQL, the in-process JobManager of each replica running the ones it claimed. Without a
// database URL the JobManager alone is the job store, as before. Design, failure modes and
// flags: docs/service.md, "Replicas".
//
//   pto_jobs(seq, id, request_id UNIQUE, state, label, scene_id, request, deadline_us, owner,
//            lease_until, attempt, cancel_requested, improvements, sequence, finishes, job)
//
// - SubmitPlan inserts a queued row (owner NULL) holding the PlanRequest with its stored scene's
//   version pinned, under an advisory lock that makes the queue limit (--max-queued, queued rows
//   without an owner) and request_id (a unique index) hold across replicas. A Plan call's job
//   runs on the replica that serves the call at once; the writer inserts its row, owned by that
//   replica, before the job's first state write (so the call never waits for the database).
// - Each replica's claimer takes rows with SELECT ... FOR UPDATE SKIP LOCKED, as many as it has
//   idle workers: queued rows without an owner, and rows whose owner's lease expired. A claim
//   sets owner, attempt + 1 (the fencing token) and lease_until.
// - The owner's writer stores the job (pto.v1.Job with its best tree) on every improvement, on
//   progress (at most every progress interval) and at the end, each write fenced by owner and
//   attempt, and sends NOTIFY pto_job_changed with the id; the heartbeat renews the leases every
//   third of a lease, sees cancel_requested, and finds the jobs it lost (their local runs are
//   cancelled, never written).
// - A replica that dies stops renewing: after the lease expires another replica claims the job
//   and runs it again from the start (same id; improvements count on). A job is finished by one
//   attempt only: the final write needs the current attempt (finishes counts final writes).
// - Watchers on other replicas LISTEN on pto_job_changed and read the row (ids in NOTIFY payloads,
//   never trees); CancelJob sets cancel_requested and sends NOTIFY pto_job_cancel.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/support/status.h>

#include "pto/server/job_manager.h"
#include "pto/server/plan_request.h"
#include "pto/server/postgres_connection.h"
#include "pto/server/scene_registry.h"
#include "pto/v1/planner_service.pb.h"

namespace pto::server {

/// A job's row as any replica reads it.
struct StoredJob {
  pto::v1::Job job;  ///< as last written, with its best tree
  std::uint64_t improvements = 0;
  std::uint64_t sequence = 0;
  /// 1 for the next queued row to be claimed, 2 for the one after, ...; 0 when not queued.
  std::uint32_t queue_position = 0;
  [[nodiscard]] bool finished() const;
};

/// ListJobs' filter on the rows.
struct JobFilter {
  std::optional<JobState> state;
  std::string label;
  std::string scene_id;
  bool label_contains = false;  ///< `label` matches labels containing it (the web view's filter)
};

class PostgresJobStore {
 public:
  struct Options {
    std::string url;
    /// This replica's name in owner columns; empty: host-pid-random.
    std::string replica_id;
    /// How long a claim holds without a heartbeat (--lease-seconds).
    std::chrono::milliseconds lease{3000};
    /// Queued rows without an owner, cluster-wide (--max-queued).
    std::size_t max_queued = 64;
    /// Jobs this replica runs at once (--workers).
    int workers = 1;
    /// Finished rows kept, cluster-wide (--job-history); older ones are deleted.
    std::size_t job_history = 1000;
    /// The server's per-job limits, for the jobs it claims.
    JobLimits limits;
  };

  /// Connects (four connections: requests, claimer, writer, listener). Throws
  /// std::runtime_error ("cannot connect: ...") when it cannot.
  PostgresJobStore(Options options, JobManager& jobs, const SceneRegistry& registry);
  /// stop(), then closes the connections.
  ~PostgresJobStore();
  PostgresJobStore(const PostgresJobStore&) = delete;
  PostgresJobStore& operator=(const PostgresJobStore&) = delete;

  [[nodiscard]] const std::string& replicaId() const { return options_.replica_id; }

  /// SubmitPlan: a queued row for `plan` (resolved from `request` here, so errors are the
  /// caller's); with a request_id already used, that job. RESOURCE_EXHAUSTED past the queue
  /// limit, UNAVAILABLE when the database fails.
  grpc::Status submit(const pto::v1::PlanRequest& request, const ResolvedPlan& plan,
                      pto::v1::Job& out);
  /// Plan: a row owned by this replica, run here at once (the local queue, if the workers are
  /// busy); `job` is the local job.
  grpc::Status submitOwned(const pto::v1::PlanRequest& request, ResolvedPlan plan,
                           std::shared_ptr<Job>& job);
  /// The job if this replica runs it now (its local state is the freshest); else null.
  [[nodiscard]] std::shared_ptr<Job> local(const std::string& id) const;
  /// The row; NOT_FOUND or UNAVAILABLE.
  grpc::Status get(const std::string& id, StoredJob& out);
  /// Newest first, from `offset`, at most `limit` rows (without trees); `more` when there are more.
  grpc::Status list(const JobFilter& filter, std::size_t offset, int limit,
                    std::vector<pto::v1::Job>& out, bool& more);
  /// CancelJob for a job this replica does not run: a queued row ends here; a running one is
  /// flagged and its owner told. Waits up to `wait` for the final state; `out` without tree.
  grpc::Status cancel(const std::string& id, std::chrono::milliseconds wait, pto::v1::Job& out);

  /// Called on the listener's thread (it must not block) with the row after every change the
  /// owner notifies (and at least every half second), and with null when the store stops.
  using Watcher = std::function<void(std::shared_ptr<const StoredJob>)>;
  int watch(const std::string& id, Watcher watcher);
  void unwatch(const std::string& id, int token);

  /// Shutdown, first step: claims no more jobs; jobs then cancelled by the server's shutdown are
  /// not recorded as cancelled but released (stop()).
  void beginShutdown();
  /// Writes what is pending, releases this replica's unfinished jobs to the queue (another
  /// replica takes them at once), tells watchers, joins the threads. Idempotent.
  void stop();

 private:
  /// A Plan job's row, until the writer has inserted it.
  struct PendingInsert {
    std::string request, listing, label, scene_id;
    std::optional<std::int64_t> deadline_us;
  };
  struct Owned {
    std::shared_ptr<Job> job;
    std::shared_ptr<PendingInsert> insert;  ///< null once the row exists
    long long attempt = 0;
    std::uint64_t base_improvements = 0;  ///< the row's count when this attempt began
    int listener = -1;
  };
  struct Claimed;

  void claimLoop();
  void writerLoop();
  void listenLoop();
  /// Claims up to `count` rows and starts them here.
  void claim(int count);
  void start(const Claimed& row);
  /// Runs `job` here as the owner of the row's `attempt`.
  void adopt(const std::shared_ptr<Job>& job, long long attempt, std::uint64_t base,
             std::shared_ptr<PendingInsert> insert = nullptr);
  /// The writer's INSERT of a Plan job's row; false when the database failed.
  bool insertOwned(const std::string& id, const PendingInsert& row);
  /// Writes an owned job's state (the writer's thread).
  void flush(const std::string& id);
  void heartbeat();
  /// Ends a claimed row that does not run (cancelled before it started, or unresolvable).
  void finishUnstarted(const Claimed& row, JobState state, const std::string& message);
  void markDirty(const std::string& id);
  void deliver(PostgresConnection& connection, const std::set<std::string>& ids);
  grpc::Status unavailable(const PostgresConnection& connection) const;
  /// Reads a row on `connection`; nullopt when missing or on error (`error` says which).
  std::optional<StoredJob> read(PostgresConnection& connection, const std::string& id,
                                bool& error);

  Options options_;
  JobManager& jobs_;
  const SceneRegistry& registry_;

  mutable std::mutex rpc_mutex_;
  std::unique_ptr<PostgresConnection> rpc_;  ///< guarded by rpc_mutex_
  std::unique_ptr<PostgresConnection> claim_connection_, writer_connection_, listen_connection_;

  mutable std::mutex mutex_;
  std::condition_variable wake_claimer_, wake_writer_;
  std::map<std::string, Owned> owned_;
  std::set<std::string> dirty_;
  std::map<std::string, std::map<int, Watcher>> watchers_;
  int next_watch_ = 0;
  bool claim_wanted_ = false;
  bool claiming_ = true;
  bool draining_ = false;
  bool stopping_ = false;
  std::mutex stop_mutex_;
  bool stopped_ = false;
  std::thread claimer_, writer_, listener_;
};

}  // namespace pto::server
