#include "pto/server/postgres_job_store.h"

#include <unistd.h>

#include <random>

#include "pto/core/base/log.h"
#include "pto/server/job_conversion.h"

namespace pto::server {
namespace {

// The advisory lock that serialises submissions cluster-wide (queue limit, request ids).
constexpr long long kSubmitLockKey = 0x70746f4a6f627321;  // "ptoJobs!"
constexpr const char* kChanged = "pto_job_changed";
constexpr const char* kCancel = "pto_job_cancel";
constexpr const char* kQueued = "pto_job_queued";
constexpr const char* kCancelReason = "cancelled by CancelJob";
// Watched rows are read again at least this often (a notification lost to a reconnect).
constexpr std::chrono::milliseconds kWatchRefresh{500};
constexpr std::chrono::milliseconds kCancelPoll{20};

std::int64_t unixMicros(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count();
}

std::string madeReplicaId() {
  char host[64] = {};
  ::gethostname(host, sizeof(host) - 1);
  std::random_device random;
  char id[128];
  std::snprintf(id, sizeof(id), "%s-%d-%08x", host, static_cast<int>(::getpid()), random());
  return id;
}

// 64 random bits: unique across replicas in practice, and the id column's UNIQUE constraint
// refuses the one-in-2^64 clash rather than mixing two jobs.
std::string newJobId() {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  char id[48];
  std::snprintf(id, sizeof(id), "job-%016llx", static_cast<unsigned long long>(rng()));
  return id;
}

// The row's copy of `request`: a stored scene's version pinned to the one resolved, so that a
// replica taking the job plans exactly what was submitted.
std::string pinnedRequest(const pto::v1::PlanRequest& request, const ResolvedPlan& plan) {
  pto::v1::PlanRequest pinned = request;
  if (pinned.has_stored() && !plan.meta.scene_id.empty()) {
    pinned.mutable_stored()->set_version(plan.meta.scene_version);
  }
  return pinned.SerializeAsString();
}

// The Job message of a job that has not started (or ends without starting): its listing fields
// from the row's message (or the plan) and `state`, through the one conversion (jobToProto).
pto::v1::Job unstartedJob(const std::string& id, const JobMetadata& meta,
                          std::chrono::system_clock::time_point submitted, JobState state,
                          const std::string& message) {
  JobSnapshot s;
  s.id = id;
  s.meta = meta;
  s.state = state;
  s.submitted = submitted;
  s.message = message;
  if (isFinal(state)) s.finished = std::chrono::system_clock::now();
  return jobToProto(s, true);
}

JobMetadata metaOf(const pto::v1::Job& job) {
  JobMetadata meta;
  meta.label = job.label();
  meta.scene_id = job.scene().scene_id();
  meta.scene_version = job.scene().version();
  meta.scene_digest = job.scene_digest();
  return meta;
}

std::chrono::system_clock::time_point submittedOf(const pto::v1::Job& job) {
  return std::chrono::system_clock::time_point(
      std::chrono::milliseconds(job.submitted_unix_ms()));
}

void withoutTree(pto::v1::Job& job) {
  job.clear_best();
  if (job.has_final()) job.mutable_final()->clear_tree();
}

std::string leaseMillis(std::chrono::milliseconds lease) { return std::to_string(lease.count()); }

}  // namespace

bool StoredJob::finished() const {
  const pto::v1::JobState s = job.state();
  return s == pto::v1::JOB_STATE_DONE || s == pto::v1::JOB_STATE_CANCELLED ||
         s == pto::v1::JOB_STATE_FAILED;
}

/// A row the claimer took.
struct PostgresJobStore::Claimed {
  std::string id;
  std::string request;
  std::optional<std::int64_t> deadline_us;
  long long attempt = 0;
  std::uint64_t improvements = 0;
  bool cancel_requested = false;
  pto::v1::Job job;
};

PostgresJobStore::PostgresJobStore(Options options, JobManager& jobs,
                                   const SceneRegistry& registry)
    : options_(std::move(options)), jobs_(jobs), registry_(registry) {
  if (options_.replica_id.empty()) options_.replica_id = madeReplicaId();
  rpc_ = std::make_unique<PostgresConnection>(options_.url);
  claim_connection_ = std::make_unique<PostgresConnection>(options_.url);
  writer_connection_ = std::make_unique<PostgresConnection>(options_.url);
  listen_connection_ = std::make_unique<PostgresConnection>(options_.url);
  listen_connection_->listen({kChanged, kCancel, kQueued});
  claimer_ = std::thread([this] { claimLoop(); });
  writer_ = std::thread([this] { writerLoop(); });
  listener_ = std::thread([this] { listenLoop(); });
  core::log::info("event=job_store_started replica=" + options_.replica_id +
                  " lease_ms=" + leaseMillis(options_.lease));
}

PostgresJobStore::~PostgresJobStore() { stop(); }

grpc::Status PostgresJobStore::unavailable(const PostgresConnection& connection) const {
  return {grpc::StatusCode::UNAVAILABLE, "database_url: " + connection.error()};
}

grpc::Status PostgresJobStore::submit(const pto::v1::PlanRequest& request,
                                      const ResolvedPlan& plan, pto::v1::Job& out) {
  const std::string bytes = pinnedRequest(request, plan);
  const std::string& request_id = request.request_id();
  const std::lock_guard<std::mutex> lock(rpc_mutex_);
  PostgresConnection& db = *rpc_;
  grpc::Status status;
  const bool ok = db.transaction([&] {
    if (!db.run("SELECT pg_advisory_xact_lock(" + std::to_string(kSubmitLockKey) + ")")) {
      return false;
    }
    if (!request_id.empty()) {
      auto known = db.run("SELECT job FROM pto_jobs WHERE request_id = $1",
                          {PgParam::text(request_id)});
      if (!known) return false;
      if (known->size() > 0) {
        out.ParseFromString(known->bytes(0, 0));
        withoutTree(out);
        return true;
      }
    }
    auto queued = db.run("SELECT count(*) FROM pto_jobs WHERE state = 'queued' AND owner IS NULL");
    if (!queued) return false;
    if (static_cast<std::size_t>(queued->integer(0, 0)) >= options_.max_queued) {
      status = {grpc::StatusCode::RESOURCE_EXHAUSTED,
                "the job queue is full (" + std::to_string(queued->integer(0, 0)) +
                    " jobs waiting across the replicas); retry later"};
      return false;
    }
    const std::string id = newJobId();
    out = unstartedJob(id, plan.meta, std::chrono::system_clock::now(), JobState::kQueued, "");
    return db.run(
               "INSERT INTO pto_jobs (seq, id, request_id, state, label, scene_id, request, job) "
               "VALUES (nextval('pto_job_seq'), $1, $2, 'queued', $3, $4, $5, $6)",
               {PgParam::text(id),
                request_id.empty() ? PgParam::null() : PgParam::text(request_id),
                PgParam::text(plan.meta.label), PgParam::text(plan.meta.scene_id),
                PgParam::bytes(bytes), PgParam::bytes(out.SerializeAsString())}) &&
           db.run("SELECT pg_notify($1, '')", {PgParam::text(kQueued)});
  });
  if (!status.ok()) return status;
  if (!ok) return unavailable(db);
  return grpc::Status::OK;
}

grpc::Status PostgresJobStore::submitOwned(const pto::v1::PlanRequest& request,
                                           ResolvedPlan plan, std::shared_ptr<Job>& job) {
  // The job starts at once; its row is inserted by the writer before its first state write, so
  // the call does not wait for the database (other replicas see the job a write later).
  auto insert = std::make_shared<PendingInsert>();
  insert->request = pinnedRequest(request, plan);
  if (plan.meta.deadline) insert->deadline_us = unixMicros(*plan.meta.deadline);
  const std::string id = newJobId();
  insert->listing =
      unstartedJob(id, plan.meta, std::chrono::system_clock::now(), JobState::kQueued, "")
          .SerializeAsString();
  insert->label = plan.meta.label;
  insert->scene_id = plan.meta.scene_id;
  job = jobs_.submit(plan.problem, std::move(plan.meta), id);
  if (job == nullptr) {
    if (!jobs_.accepting()) return {grpc::StatusCode::UNAVAILABLE, "the server is shutting down"};
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            "the job queue is full (" + std::to_string(jobs_.queued()) +
                " jobs waiting); retry later"};
  }
  adopt(job, 1, 0, std::move(insert));
  return grpc::Status::OK;
}

bool PostgresJobStore::insertOwned(const std::string& id, const PendingInsert& row) {
  return writer_connection_
      ->run("INSERT INTO pto_jobs (seq, id, state, label, scene_id, request, deadline_us, "
            "owner, attempt, lease_until, job) VALUES (nextval('pto_job_seq'), $1, 'queued', $2, "
            "$3, $4, $5, $6, 1, now() + $7::bigint * interval '1 millisecond', $8)",
            {PgParam::text(id), PgParam::text(row.label), PgParam::text(row.scene_id),
             PgParam::bytes(row.request),
             row.deadline_us ? PgParam::text(std::to_string(*row.deadline_us)) : PgParam::null(),
             PgParam::text(options_.replica_id), PgParam::text(leaseMillis(options_.lease)),
             PgParam::bytes(row.listing)})
      .has_value();
}

void PostgresJobStore::adopt(const std::shared_ptr<Job>& job, long long attempt,
                             std::uint64_t base, std::shared_ptr<PendingInsert> insert) {
  const std::string id = job->id();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    Owned& owned = owned_[id];
    owned.job = job;
    owned.attempt = attempt;
    owned.base_improvements = base;
    owned.insert = std::move(insert);
  }
  const int listener = job->addListener([this, id] { markDirty(id); });
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto it = owned_.find(id);
    if (it != owned_.end()) it->second.listener = listener;
  }
  markDirty(id);  // a change before the listener was there
}

void PostgresJobStore::markDirty(const std::string& id) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    dirty_.insert(id);
  }
  wake_writer_.notify_one();
}

std::shared_ptr<Job> PostgresJobStore::local(const std::string& id) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto it = owned_.find(id);
  return it == owned_.end() ? nullptr : it->second.job;
}

std::optional<StoredJob> PostgresJobStore::read(PostgresConnection& db, const std::string& id,
                                                bool& error) {
  error = false;
  auto rows = db.run(
      "SELECT job, improvements, sequence, CASE WHEN state = 'queued' AND owner IS NULL THEN "
      "(SELECT count(*) FROM pto_jobs q WHERE q.state = 'queued' AND q.owner IS NULL "
      "AND q.seq <= j.seq) ELSE 0 END FROM pto_jobs j WHERE id = $1",
      {PgParam::text(id)});
  if (!rows) {
    error = true;
    return std::nullopt;
  }
  if (rows->size() == 0) return std::nullopt;
  StoredJob stored;
  if (!stored.job.ParseFromString(rows->bytes(0, 0))) {
    error = true;
    return std::nullopt;
  }
  stored.improvements = static_cast<std::uint64_t>(rows->integer(0, 1));
  stored.sequence = static_cast<std::uint64_t>(rows->integer(0, 2));
  stored.queue_position = static_cast<std::uint32_t>(rows->integer(0, 3));
  return stored;
}

grpc::Status PostgresJobStore::get(const std::string& id, StoredJob& out) {
  const std::lock_guard<std::mutex> lock(rpc_mutex_);
  bool error = false;
  std::optional<StoredJob> found = read(*rpc_, id, error);
  if (error) return unavailable(*rpc_);
  if (!found) {
    return {grpc::StatusCode::NOT_FOUND,
            "job_id: no job '" + id + "' (finished jobs are kept for a while)"};
  }
  out = std::move(*found);
  return grpc::Status::OK;
}

grpc::Status PostgresJobStore::list(const JobFilter& filter, std::size_t offset, int limit,
                                    std::vector<pto::v1::Job>& out, bool& more) {
  const std::lock_guard<std::mutex> lock(rpc_mutex_);
  auto rows = rpc_->run(
      "SELECT job FROM pto_jobs WHERE ($1 = '' OR state = $1) "
      "AND ($2 = '' OR label = $2 OR ($6 AND strpos(label, $2) > 0)) "
      "AND ($3 = '' OR scene_id = $3) ORDER BY seq DESC OFFSET $4::bigint LIMIT $5::bigint",
      {PgParam::text(filter.state ? toString(*filter.state) : ""), PgParam::text(filter.label),
       PgParam::text(filter.scene_id), PgParam::text(std::to_string(offset)),
       PgParam::text(std::to_string(limit + 1)),
       PgParam::text(filter.label_contains ? "true" : "false")});
  if (!rows) return unavailable(*rpc_);
  more = rows->size() > limit;
  for (int row = 0; row < rows->size() && row < limit; ++row) {
    pto::v1::Job job;
    job.ParseFromString(rows->bytes(row, 0));
    withoutTree(job);
    out.push_back(std::move(job));
  }
  return grpc::Status::OK;
}

grpc::Status PostgresJobStore::cancel(const std::string& id, std::chrono::milliseconds wait,
                                      pto::v1::Job& out) {
  {
    const std::lock_guard<std::mutex> lock(rpc_mutex_);
    PostgresConnection& db = *rpc_;
    auto flagged = db.run(
        "UPDATE pto_jobs SET cancel_requested = true WHERE id = $1 "
        "RETURNING state, owner IS NULL, job",
        {PgParam::text(id)});
    if (!flagged) return unavailable(db);
    if (flagged->size() == 0) {
      return {grpc::StatusCode::NOT_FOUND,
              "job_id: no job '" + id + "' (finished jobs are kept for a while)"};
    }
    pto::v1::Job row;
    row.ParseFromString(flagged->bytes(0, 2));
    if (flagged->text(0, 0) == "queued" && flagged->boolean(0, 1)) {
      // Nobody runs it: it ends here (unless a claimer took it meanwhile: then the owner sees
      // the flag at its next heartbeat or at the notification).
      const pto::v1::Job final = unstartedJob(id, metaOf(row), submittedOf(row),
                                              JobState::kCancelled, kCancelReason);
      (void)db.run(
          "WITH u AS (UPDATE pto_jobs SET state = 'cancelled', job = $2, finishes = finishes + 1, "
          "sequence = sequence + 1 WHERE id = $1 AND owner IS NULL AND state = 'queued' "
          "RETURNING id) SELECT pg_notify($3, id) FROM u",
          {PgParam::text(id), PgParam::bytes(final.SerializeAsString()), PgParam::text(kChanged)});
    } else {
      (void)db.run("SELECT pg_notify($1, $2)", {PgParam::text(kCancel), PgParam::text(id)});
    }
  }
  const auto end = std::chrono::steady_clock::now() + wait;
  StoredJob stored;
  while (true) {
    grpc::Status status = get(id, stored);
    if (!status.ok()) return status;
    if (stored.finished() || std::chrono::steady_clock::now() >= end) break;
    std::this_thread::sleep_for(kCancelPoll);
  }
  out = std::move(stored.job);
  withoutTree(out);
  return grpc::Status::OK;
}

int PostgresJobStore::watch(const std::string& id, Watcher watcher) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const int token = next_watch_++;
  watchers_[id].emplace(token, std::move(watcher));
  return token;
}

void PostgresJobStore::unwatch(const std::string& id, int token) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto it = watchers_.find(id);
  if (it == watchers_.end()) return;
  it->second.erase(token);
  if (it->second.empty()) watchers_.erase(it);
}

// ---- The claimer ---------------------------------------------------------------------------------

void PostgresJobStore::claimLoop() {
  // Expired leases are not notified: they are looked for at least this often.
  const auto poll = std::min(std::chrono::milliseconds(250), options_.lease / 4);
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    wake_claimer_.wait_for(lock, poll, [&] { return claim_wanted_ || stopping_; });
    claim_wanted_ = false;
    if (stopping_) break;
    if (!claiming_) continue;
    lock.unlock();
    const long long busy = static_cast<long long>(jobs_.running() + jobs_.queued());
    const long long idle = options_.workers - busy;
    if (idle > 0) claim(static_cast<int>(idle));
    lock.lock();
  }
}

void PostgresJobStore::claim(int count) {
  PostgresConnection& db = *claim_connection_;
  auto rows = db.run(
      "UPDATE pto_jobs j SET owner = $1, state = 'running', attempt = j.attempt + 1, "
      "lease_until = now() + $2::bigint * interval '1 millisecond' "
      "FROM (SELECT seq FROM pto_jobs WHERE state IN ('queued', 'running') "
      "AND (owner IS NULL OR lease_until < now()) ORDER BY seq LIMIT $3::bigint "
      "FOR UPDATE SKIP LOCKED) c WHERE j.seq = c.seq "
      "RETURNING j.id, j.request, j.deadline_us, j.attempt, j.improvements, "
      "j.cancel_requested, j.job",
      {PgParam::text(options_.replica_id), PgParam::text(leaseMillis(options_.lease)),
       PgParam::text(std::to_string(count))});
  if (!rows) {
    core::log::warn("event=job_claim_failed error=" + logValue(db.error()));
    return;
  }
  for (int row = 0; row < rows->size(); ++row) {
    Claimed claimed;
    claimed.id = rows->text(row, 0);
    claimed.request = rows->bytes(row, 1);
    if (!rows->null(row, 2)) claimed.deadline_us = rows->integer(row, 2);
    claimed.attempt = rows->integer(row, 3);
    claimed.improvements = static_cast<std::uint64_t>(rows->integer(row, 4));
    claimed.cancel_requested = rows->boolean(row, 5);
    claimed.job.ParseFromString(rows->bytes(row, 6));
    core::log::info("event=job_claimed job=" + claimed.id +
                    " attempt=" + std::to_string(claimed.attempt));
    start(claimed);
  }
}

void PostgresJobStore::start(const Claimed& row) {
  if (row.cancel_requested) {
    finishUnstarted(row, JobState::kCancelled, kCancelReason);
    return;
  }
  pto::v1::PlanRequest request;
  if (!request.ParseFromString(row.request)) {
    finishUnstarted(row, JobState::kFailed, "the stored request does not parse");
    return;
  }
  std::optional<std::chrono::system_clock::time_point> deadline;
  if (row.deadline_us) {
    deadline = std::chrono::system_clock::time_point(std::chrono::microseconds(*row.deadline_us));
  }
  ResolvedPlan plan;
  const grpc::Status resolved =
      resolvePlanRequest(request, registry_, options_.limits, deadline, plan, &jobs_);
  if (!resolved.ok()) {
    finishUnstarted(row, JobState::kFailed, resolved.error_message());
    return;
  }
  std::shared_ptr<Job> job = jobs_.submit(plan.problem, std::move(plan.meta), row.id);
  if (job == nullptr) {
    // Not here after all (the local queue is full, or shutting down): back to the queue.
    (void)claim_connection_->run(
        "UPDATE pto_jobs SET owner = NULL, state = 'queued', lease_until = NULL "
        "WHERE id = $1 AND owner = $2 AND attempt = $3::integer",
        {PgParam::text(row.id), PgParam::text(options_.replica_id),
         PgParam::text(std::to_string(row.attempt))});
    return;
  }
  adopt(job, row.attempt, row.improvements);
}

void PostgresJobStore::finishUnstarted(const Claimed& row, JobState state,
                                       const std::string& message) {
  const pto::v1::Job final =
      unstartedJob(row.id, metaOf(row.job), submittedOf(row.job), state, message);
  (void)claim_connection_->run(
      "WITH u AS (UPDATE pto_jobs SET state = $4, job = $5, finishes = finishes + 1, "
      "sequence = sequence + 1, lease_until = NULL WHERE id = $1 AND owner = $2 "
      "AND attempt = $3::integer RETURNING id) SELECT pg_notify($6, id) FROM u",
      {PgParam::text(row.id), PgParam::text(options_.replica_id),
       PgParam::text(std::to_string(row.attempt)), PgParam::text(toString(state)),
       PgParam::bytes(final.SerializeAsString()), PgParam::text(kChanged)});
}

// ---- The writer and the heartbeat ------------------------------------------------------------------

void PostgresJobStore::writerLoop() {
  const auto beat = options_.lease / 3;
  auto next_beat = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    wake_writer_.wait_until(lock, next_beat, [&] { return !dirty_.empty() || stopping_; });
    const bool last = stopping_;
    const std::set<std::string> ids = std::move(dirty_);
    dirty_.clear();
    lock.unlock();
    for (const std::string& id : ids) flush(id);
    if (last || std::chrono::steady_clock::now() >= next_beat) {
      heartbeat();
      next_beat = std::chrono::steady_clock::now() + beat;
    }
    lock.lock();
    if (last && dirty_.empty()) break;
  }
}

void PostgresJobStore::flush(const std::string& id) {
  Owned owned;
  bool draining = false;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto it = owned_.find(id);
    if (it == owned_.end()) return;
    owned = it->second;
    draining = draining_;
  }
  if (owned.insert != nullptr) {
    if (!insertOwned(id, *owned.insert)) {
      core::log::warn("event=job_insert_failed job=" + id +
                      " error=" + logValue(writer_connection_->error()));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      markDirty(id);
      return;
    }
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto it = owned_.find(id);
    if (it != owned_.end()) it->second.insert = nullptr;
  }
  const JobSnapshot snapshot = owned.job->snapshot();
  const bool final = isFinal(snapshot.state);
  const bool released = final && draining && snapshot.state == JobState::kCancelled &&
                        snapshot.message == kShutdownReason;
  bool lost = false;
  if (!released) {
    const pto::v1::Job job = jobToProto(snapshot, true);
    auto written = writer_connection_->run(
        "WITH u AS (UPDATE pto_jobs SET state = $4, job = $5, improvements = $6::bigint, "
        "sequence = sequence + 1, finishes = finishes + $7::integer, lease_until = CASE WHEN "
        "$7::integer = 1 THEN NULL ELSE lease_until END WHERE id = $1 AND owner = $2 "
        "AND attempt = $3::integer RETURNING id) SELECT pg_notify($8, id) FROM u",
        {PgParam::text(id), PgParam::text(options_.replica_id),
         PgParam::text(std::to_string(owned.attempt)), PgParam::text(toString(snapshot.state)),
         PgParam::bytes(job.SerializeAsString()),
         PgParam::text(std::to_string(owned.base_improvements + snapshot.improvements)),
         PgParam::text(final ? "1" : "0"), PgParam::text(kChanged)});
    if (!written) {
      // The database is away: keep the job dirty; the next round writes its newest state.
      core::log::warn("event=job_write_failed job=" + id +
                      " error=" + logValue(writer_connection_->error()));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      markDirty(id);
      return;
    }
    lost = written->size() == 0;
  }
  if (!final && !lost) return;
  if (lost && !final) {
    core::log::warn("event=job_lost job=" + id + " (another replica took it over)");
    owned.job->cancel("another replica took the job over");
  }
  owned.job->removeListener(owned.listener);
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    owned_.erase(id);
    claim_wanted_ = true;
  }
  wake_claimer_.notify_one();
}

void PostgresJobStore::heartbeat() {
  PostgresConnection& db = *writer_connection_;
  auto renewed = db.run(
      "UPDATE pto_jobs SET lease_until = now() + $2::bigint * interval '1 millisecond' "
      "WHERE owner = $1 AND state IN ('queued', 'running') RETURNING id, attempt, "
      "cancel_requested",
      {PgParam::text(options_.replica_id), PgParam::text(leaseMillis(options_.lease))});
  if (!renewed) {
    core::log::warn("event=job_heartbeat_failed error=" + logValue(db.error()));
    return;
  }
  std::map<std::string, std::pair<long long, bool>> held;
  for (int row = 0; row < renewed->size(); ++row) {
    held[renewed->text(row, 0)] = {renewed->integer(row, 1), renewed->boolean(row, 2)};
  }
  std::vector<std::string> lost;
  std::vector<std::string> cancelled;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, owned] : owned_) {
      if (owned.insert != nullptr) continue;  // its row is not written yet
      const auto it = held.find(id);
      if (it == held.end() || it->second.first != owned.attempt) {
        if (!owned.job->finished()) lost.push_back(id);
      } else if (it->second.second) {
        cancelled.push_back(id);
      }
    }
  }
  for (const std::string& id : cancelled) jobs_.cancel(id, kCancelReason);
  for (const std::string& id : lost) markDirty(id);  // flush() finds the loss and cancels
  (void)db.run(
      "DELETE FROM pto_jobs WHERE seq IN (SELECT seq FROM pto_jobs WHERE state NOT IN "
      "('queued', 'running') ORDER BY seq DESC OFFSET $1::bigint)",
      {PgParam::text(std::to_string(options_.job_history))});
}

// ---- The listener -------------------------------------------------------------------------------

void PostgresJobStore::listenLoop() {
  PostgresConnection& db = *listen_connection_;
  auto next_refresh = std::chrono::steady_clock::now() + kWatchRefresh;
  while (true) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) break;
    }
    std::set<std::string> changed;
    for (const auto& [channel, payload] : db.notifications(100)) {
      if (channel == kChanged) {
        changed.insert(payload);
      } else if (channel == kCancel) {
        if (local(payload) != nullptr) jobs_.cancel(payload, kCancelReason);
      } else if (channel == kQueued) {
        {
          const std::lock_guard<std::mutex> lock(mutex_);
          claim_wanted_ = true;
        }
        wake_claimer_.notify_one();
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= next_refresh) {
      next_refresh = now + kWatchRefresh;
      const std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [id, watchers] : watchers_) changed.insert(id);
    }
    deliver(db, changed);
  }
}

void PostgresJobStore::deliver(PostgresConnection& db, const std::set<std::string>& ids) {
  for (const std::string& id : ids) {
    std::vector<Watcher> targets;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      const auto it = watchers_.find(id);
      if (it == watchers_.end()) continue;
      for (const auto& [token, watcher] : it->second) targets.push_back(watcher);
    }
    bool error = false;
    std::optional<StoredJob> row = read(db, id, error);
    if (!row) continue;  // gone, or the database is away: the next refresh tries again
    const auto shared = std::make_shared<const StoredJob>(std::move(*row));
    for (const Watcher& watcher : targets) watcher(shared);
  }
}

// ---- Shutdown -----------------------------------------------------------------------------------

void PostgresJobStore::beginShutdown() {
  const std::lock_guard<std::mutex> lock(mutex_);
  claiming_ = false;
  draining_ = true;
}

void PostgresJobStore::stop() {
  const std::lock_guard<std::mutex> guard(stop_mutex_);
  if (stopped_) return;
  stopped_ = true;
  beginShutdown();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_writer_.notify_all();
  wake_claimer_.notify_all();
  if (writer_.joinable()) writer_.join();
  if (claimer_.joinable()) claimer_.join();
  if (listener_.joinable()) listener_.join();
  // What this replica still holds goes back to the queue for another replica, at once.
  auto released = writer_connection_->run(
      "UPDATE pto_jobs SET owner = NULL, state = 'queued', lease_until = NULL "
      "WHERE owner = $1 AND state IN ('queued', 'running') RETURNING id",
      {PgParam::text(options_.replica_id)});
  if (released && released->size() > 0) {
    (void)writer_connection_->run("SELECT pg_notify($1, '')", {PgParam::text(kQueued)});
    core::log::info("event=jobs_released count=" + std::to_string(released->size()));
  }
  std::map<std::string, std::map<int, Watcher>> watchers;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    watchers.swap(watchers_);
  }
  for (const auto& [id, list] : watchers) {
    for (const auto& [token, watcher] : list) watcher(nullptr);
  }
}

}  // namespace pto::server
