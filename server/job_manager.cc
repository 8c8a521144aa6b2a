#include "pto/server/job_manager.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <random>

#include "pto/core/base/check.h"
#include "pto/core/base/log.h"
#include "pto/server/request_limits.h"

namespace pto::server {

const char* toString(JobState state) {
  switch (state) {
    case JobState::kQueued:
      return "queued";
    case JobState::kRunning:
      return "running";
    case JobState::kDone:
      return "done";
    case JobState::kCancelled:
      return "cancelled";
    case JobState::kFailed:
      return "failed";
  }
  return "unknown";
}

double plannableSeconds(std::chrono::system_clock::time_point deadline) {
  const double left =
      std::chrono::duration<double>(deadline - std::chrono::system_clock::now()).count();
  // A quarter of the time, at most kFinalMessageSeconds, is left for the final message.
  return left - std::min(kFinalMessageSeconds, 0.25 * left);
}

bool isFinal(JobState s) {
  return s == JobState::kDone || s == JobState::kCancelled || s == JobState::kFailed;
}

std::string logValue(const std::string& value) {
  const bool plain = !value.empty() && value.find_first_of(" \t\n\r\"=\\") == std::string::npos;
  if (plain) return value;
  std::string out = "\"";
  for (const char c : value) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "\"";
}

namespace {

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", v);
  return buffer;
}

}  // namespace

Job::Job(std::string id, JobMetadata meta, std::shared_ptr<const core::Problem> problem)
    : id_(std::move(id)),
      problem_(std::move(problem)),
      deadline_(meta.deadline),
      roadmap_key_(meta.roadmap_key) {
  snapshot_.id = id_;
  snapshot_.meta = std::move(meta);
  snapshot_.submitted = std::chrono::system_clock::now();
}

JobSnapshot Job::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snapshot_;
}

bool Job::finished() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return isFinal(snapshot_.state);
}

bool Job::waitFinished(std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return isFinal(snapshot_.state); });
}

void Job::cancel(std::string reason) {
  bool was_queued = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (isFinal(snapshot_.state)) return;
    if (!cancel_.exchange(true)) snapshot_.message = std::move(reason);
    was_queued = snapshot_.state == JobState::kQueued;
  }
  if (was_queued) {
    // Not started: it ends here; the worker that pops it skips it.
    update([](JobSnapshot& s) {
      if (s.state != JobState::kQueued) return;  // timed out in the queue meanwhile
      s.state = JobState::kCancelled;
      s.finished = std::chrono::system_clock::now();
    });
  }
}

int Job::addListener(Listener listener) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int id = next_listener_++;
  listeners_.emplace(id, std::move(listener));
  return id;
}

void Job::removeListener(int id) {
  std::lock_guard<std::mutex> lock(mutex_);
  listeners_.erase(id);
}

template <typename F>
void Job::update(F&& change) {
  std::vector<Listener> to_call;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    change(snapshot_);
    ++snapshot_.sequence;
    for (const auto& [id, l] : listeners_) to_call.push_back(l);
  }
  changed_.notify_all();
  for (const auto& l : to_call) l();
}

JobManager::JobManager(Options options) : options_(options) {
  const int n = options_.workers > 0 ? options_.workers : 1;
  for (int i = 0; i < n; ++i) workers_.emplace_back([this] { workerLoop(); });
  deadline_thread_ = std::thread([this] { deadlineLoop(); });
}

JobManager::~JobManager() { shutdown(std::chrono::milliseconds(0)); }

std::shared_ptr<Job> JobManager::submit(std::shared_ptr<const core::Problem> problem,
                                        JobMetadata meta, std::string id) {
  std::shared_ptr<Job> job;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!accepting_ || queue_.size() >= options_.max_queued) return nullptr;
    static thread_local std::mt19937_64 rng{std::random_device{}()};
    if (id.empty()) {
      char made[48];
      std::snprintf(made, sizeof(made), "job-%llu-%08llx",
                    static_cast<unsigned long long>(next_id_++),
                    static_cast<unsigned long long>(rng() & 0xffffffffULL));
      id = made;
    }
    if (jobs_.count(id) > 0) return nullptr;
    std::string line = "event=job_submitted job=" + id;
    if (!meta.label.empty()) line += " label=" + logValue(clipped(meta.label));
    if (!meta.scene_id.empty()) {
      line += " scene=" + logValue(meta.scene_id) + " version=" + std::to_string(meta.scene_version);
    }
    line += " hypotheses=" + std::to_string(problem->hypotheses().size());
    job = std::make_shared<Job>(id, std::move(meta), std::move(problem));
    jobs_.emplace(job->id(), job);
    queue_.push_back(job);
    work_.notify_one();
    deadlines_.notify_one();
    core::log::info(line);
  }
  return job;
}

std::shared_ptr<Job> JobManager::find(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = jobs_.find(id);
  return it == jobs_.end() ? nullptr : it->second;
}

bool JobManager::cancel(const std::string& id, std::string reason) {
  const auto job = find(id);
  if (!job) return false;
  job->cancel(std::move(reason));
  // A queued job ends here: take it out of the queue so that it no longer counts against the
  // limit, and account for it as a worker would.
  bool dequeued = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = std::find(queue_.begin(), queue_.end(), job);
    if (it != queue_.end()) {
      queue_.erase(it);
      dequeued = true;
    }
  }
  if (dequeued) finished(job);
  return true;
}

std::vector<JobSnapshot> JobManager::list(std::optional<JobState> state) const {
  std::vector<std::shared_ptr<Job>> jobs;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, job] : jobs_) jobs.push_back(job);
  }
  std::vector<JobSnapshot> out;
  for (const auto& job : jobs) {
    JobSnapshot s = job->snapshot();
    if (!state || s.state == *state) out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(), [](const JobSnapshot& a, const JobSnapshot& b) {
    return a.submitted != b.submitted ? a.submitted > b.submitted : a.id > b.id;
  });
  return out;
}

bool JobManager::accepting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return accepting_;
}

std::size_t JobManager::queued() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queue_.size();
}

std::size_t JobManager::running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_;
}

void JobManager::shutdown(std::chrono::milliseconds grace) {
  std::vector<std::shared_ptr<Job>> all;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    accepting_ = false;
    for (const auto& [id, job] : jobs_) all.push_back(job);
  }
  const auto deadline = std::chrono::steady_clock::now() + grace;
  for (const auto& job : all) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0 || !job->waitFinished(left)) break;
  }
  for (const auto& job : all) job->cancel(kShutdownReason);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_.notify_all();
  deadlines_.notify_all();
  for (auto& w : workers_) {
    if (w.joinable()) w.join();
  }
  if (deadline_thread_.joinable()) deadline_thread_.join();
}

std::size_t JobManager::queuePosition(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 0; i < queue_.size(); ++i) {
    if (queue_[i]->id() == id) return i + 1;
  }
  return 0;
}

void JobManager::deadlineLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    const auto now = std::chrono::system_clock::now();
    auto next = std::chrono::system_clock::time_point::max();
    std::vector<std::shared_ptr<Job>> expired;
    for (auto it = queue_.begin(); it != queue_.end();) {
      const auto& deadline = (*it)->deadline_;
      if (deadline && !(*it)->cancelRequested() && *deadline - now <= kQueuedExpiry) {
        expired.push_back(*it);
        it = queue_.erase(it);
        continue;
      }
      if (deadline) next = std::min(next, *deadline - kQueuedExpiry);
      ++it;
    }
    if (!expired.empty()) {
      lock.unlock();
      for (const auto& job : expired) {
        timeOut(*job, "the call's deadline came while the job waited in the queue");
        finished(job);
      }
      lock.lock();
      continue;
    }
    if (next == std::chrono::system_clock::time_point::max()) {
      deadlines_.wait(lock);
    } else {
      deadlines_.wait_until(lock, next);
    }
  }
}

void JobManager::timeOut(Job& job, const std::string& why) {
  core::PlanResult result;
  result.status = core::PlanStatus::kNoSolution;
  result.termination = core::Termination::kTimeBudget;
  result.message = why;
  const core::HypothesisSpace& hypotheses = job.problem_->hypotheses();
  for (int h = 0; h < hypotheses.size(); ++h) result.unsolved.push_back(hypotheses.name(h));
  job.update([&](JobSnapshot& s) {
    if (isFinal(s.state)) return;
    s.meta.server_limited_time = true;
    s.meta.deadline_limited_time = true;
    s.result = std::move(result);
    s.state = JobState::kDone;
    s.finished = std::chrono::system_clock::now();
  });
}

bool JobManager::fitToDeadline(Job& job, core::Planner& planner) {
  double budget = job.problem_->scene().planner.time_budget;
  if (job.deadline_) {
    const double plannable = plannableSeconds(*job.deadline_);
    if (plannable < kMinPlanningSeconds) return false;
    if (budget <= 0.0 || budget > plannable) {
      budget = plannable;
      planner.limitTimeBudget(budget);
      job.update([](JobSnapshot& s) {
        s.meta.server_limited_time = true;
        s.meta.deadline_limited_time = true;
      });
    }
  }
  job.update([&](JobSnapshot& s) { s.time_budget = budget; });
  return true;
}

void JobManager::workerLoop() {
  while (true) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_ && queue_.empty()) return;
      job = queue_.front();
      queue_.pop_front();
      ++running_;
    }
    if (!job->cancelRequested()) run(job);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --running_;
    }
    finished(job);
  }
}

void JobManager::finished(const std::shared_ptr<Job>& job) {
  const JobSnapshot s = job->snapshot();
  PTO_ASSERT(isFinal(s.state));
  std::string line = "event=job_finished job=" + s.id + " state=" + toString(s.state);
  if (s.result) {
    // A cancelled job's planner result says what its tree was, not how the job ended: the
    // status is the planner's only for a job done by itself.
    if (s.state == JobState::kDone) line += std::string(" status=") + core::toString(s.result->status);
    line += std::string(" termination=") + core::toString(s.result->termination) +
            " expected_cost=" + number(s.progress.best_cost) +
            " solved=" + number(s.progress.best_solved_probability);
  }
  line += " seconds=" + number(s.runSeconds()) + " samples=" + std::to_string(s.progress.iterations);
  if (!s.message.empty()) line += " reason=" + logValue(s.message);
  if (s.state == JobState::kFailed) {
    core::log::warn(line);
  } else {
    core::log::info(line);
  }
  if (options_.on_finished) options_.on_finished(s);
  std::vector<std::shared_ptr<Job>> drop;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    drop = trimHistory(job);
  }
  // Outside the lock: updating a job calls its listeners.
  for (const auto& old : drop) {
    old->update([](JobSnapshot& snapshot) {
      snapshot.best.reset();
      snapshot.tree_dropped = true;
    });
  }
}

std::vector<std::shared_ptr<Job>> JobManager::trimHistory(const std::shared_ptr<Job>& job) {
  std::vector<std::shared_ptr<Job>> drop;
  finished_order_.push_back(job->id());
  while (finished_order_.size() > options_.max_finished) {
    jobs_.erase(finished_order_.front());
    finished_order_.pop_front();
  }
  const JobSnapshot s = job->snapshot();
  if (s.best) {
    const std::size_t bytes = approximateBytes(*s.best);
    kept_trees_.emplace_back(job, bytes);
    kept_tree_bytes_ += bytes;
  }
  const std::size_t limit = options_.max_finished_tree_bytes;
  while (limit > 0 && kept_tree_bytes_ > limit && !kept_trees_.empty()) {
    auto [oldest, bytes] = std::move(kept_trees_.front());
    kept_trees_.pop_front();
    kept_tree_bytes_ -= bytes;
    drop.push_back(std::move(oldest));
  }
  // Records that left the history release their trees' accounting too.
  while (!kept_trees_.empty() && jobs_.count(kept_trees_.front().first->id()) == 0) {
    kept_tree_bytes_ -= kept_trees_.front().second;
    kept_trees_.pop_front();
  }
  return drop;
}

std::size_t approximateBytes(const core::PathTree& tree) {
  const auto configurations = [](const std::vector<core::Configuration>& list) {
    std::size_t bytes = list.capacity() * sizeof(core::Configuration);
    for (const core::Configuration& q : list) bytes += q.capacity() * sizeof(double);
    return bytes;
  };
  std::size_t bytes = sizeof(tree) + tree.priors.capacity() * sizeof(double);
  for (const std::string& name : tree.hypothesis_names) bytes += sizeof(name) + name.capacity();
  for (const core::PathTreeNode& node : tree.nodes) {
    bytes += sizeof(node) + node.belief.capacity() * sizeof(int) +
             node.children.capacity() * sizeof(int) + configurations(node.path);
    for (const core::ObservedState& o : node.outcome) {
      bytes += sizeof(o) + o.object.capacity() + o.state.capacity();
    }
  }
  for (const core::HypothesisTrajectory& t : tree.trajectories) {
    bytes += sizeof(t) + t.name.capacity() + configurations(t.waypoints);
  }
  return bytes;
}

void JobManager::run(const std::shared_ptr<Job>& job) {
  job->update([](JobSnapshot& s) {
    if (s.state != JobState::kQueued) return;  // cancelled between the pop and here
    s.state = JobState::kRunning;
    s.started = std::chrono::system_clock::now();
  });
  if (job->finished()) return;
  core::log::info("event=job_started job=" + job->id());
  try {
    core::Planner planner(job->problem_);
    if (!fitToDeadline(*job, planner)) {
      timeOut(*job, "the call's deadline left no time to plan when the job started");
      return;
    }
    auto last_progress = std::chrono::steady_clock::now() - options_.progress_interval;
    planner.onImprovement([&](const core::PathTree& tree, const core::PlannerStats& stats) {
      auto best = std::make_shared<const core::PathTree>(tree);
      job->update([&](JobSnapshot& s) {
        s.best = best;
        s.best_elapsed = stats.elapsed;
        s.best_found = std::chrono::system_clock::now();
        s.progress = stats;
        ++s.improvements;
      });
      core::log::info("event=job_improved job=" + job->id() +
                      " expected_cost=" + number(tree.expected_cost) +
                      " solved=" + number(tree.solved_probability) +
                      " elapsed=" + number(stats.elapsed) +
                      " vertices=" + std::to_string(stats.vertices));
    });
    planner.onProgress([&](const core::PlannerStats& stats) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_progress < options_.progress_interval) return;
      last_progress = now;
      job->update([&](JobSnapshot& s) { s.progress = stats; });
    });
    const CacheStart cache_start = startFromCache(*job, planner);
    core::PlanResult result =
        planner.solve(ompl::base::PlannerTerminationCondition([&] { return job->cancelRequested(); }));
    const bool cancelled = result.termination == core::Termination::kCancelled;
    result.tree.reset();  // the snapshot keeps it as `best`
    // Before the final: a client that sees the job end and plans again finds its roadmap;
    // unless the job stopped before replaying all of a rebased one: then after the final (a
    // cached one it stopped early in merely gets its own vertices merged: offerToCache).
    const bool tail = cache_start.rebased && planner.replayPending();
    if (!tail) offerToCache(*job, planner, cache_start.generation);
    job->update([&](JobSnapshot& s) {
      s.progress = result.stats;
      s.state = cancelled ? JobState::kCancelled : JobState::kDone;
      s.result = std::move(result);
      s.finished = std::chrono::system_clock::now();
    });
    if (tail) finishReplay(*job, planner, cache_start.generation);
    noteRebase(*job, planner);
  } catch (const std::exception& e) {
    job->update([&](JobSnapshot& s) {
      s.state = JobState::kFailed;
      s.message = e.what();
      s.finished = std::chrono::system_clock::now();
    });
  }
}

JobManager::CacheStart JobManager::startFromCache(const Job& job, core::Planner& planner) const {
  const std::string& key = job.roadmap_key_;
  if (options_.roadmap_cache == nullptr || key.empty()) return {};
  const RoadmapCache::Start start = options_.roadmap_cache->start(key);
  if (start.snapshot == nullptr) return {};
  if (!planner.fits(*start.snapshot)) {
    // Only a roadmap file that passed its checks but was made for another problem gets here.
    core::log::warn("event=roadmap_cache_unfit job=" + job.id() + " (starting cold)");
    return {};
  }
  if (!start.changed) {
    planner.startFrom(start.snapshot);  // replayed
    // What other jobs merged into the entry: inserted, checked, after the replay.
    planner.insertAfterReplay(*start.extra);
    core::log::info("event=roadmap_cache_hit job=" + job.id() +
                    " vertices=" + std::to_string(start.snapshot->vertices.size()) +
                    " extra=" + std::to_string(start.extra->size()));
    return {start.generation, false};
  }
  // An earlier version's roadmap: rebased onto this version as the job replays it (what the
  // changed solids can reach checked again when the replay reaches it, under the job's stop
  // rule), so the job's first trees come before most of it is rebased.
  (void)planner.rebaseFrom(start.snapshot, *start.changed, /*everything=*/false, /*replay=*/true);
  planner.insertAfterReplay(*start.extra);
  return {start.generation, true};
}

void JobManager::finishReplay(const Job& job, core::Planner& planner,
                              std::uint64_t generation) const {
  // The job has ended; the rest of the rebased roadmap and the job's own vertices become the
  // version's entry, so the next job on it starts from all of it. Shutdown stops it.
  try {
    planner.finishReplay(ompl::base::PlannerTerminationCondition([this] { return !accepting(); }));
    if (!planner.replayPending()) offerToCache(job, planner, generation);
  } catch (const std::exception& e) {
    core::log::warn("event=roadmap_cache_replay_failed job=" + job.id() + " error=" + e.what());
  }
}

void JobManager::noteRebase(const Job& job, const core::Planner& planner) const {
  const core::RebaseStats r = planner.rebaseStats();
  if (options_.roadmap_cache == nullptr || r.vertices == 0) return;
  options_.roadmap_cache->noteRebase(r.motions_rechecked, r.motions);
  core::log::info("event=roadmap_cache_rebase job=" + job.id() +
                  " vertices=" + std::to_string(r.vertices) +
                  " vertices_rechecked=" + std::to_string(r.vertices_rechecked) +
                  " motions=" + std::to_string(r.motions) +
                  " motions_rechecked=" + std::to_string(r.motions_rechecked) +
                  " seconds=" + std::to_string(r.seconds));
}

void JobManager::offerToCache(const Job& job, const core::Planner& planner,
                              std::uint64_t generation) const {
  const std::string& key = job.roadmap_key_;
  RoadmapCache* cache = options_.roadmap_cache.get();
  if (cache == nullptr || key.empty()) return;
  // Its whole roadmap replaces the entry it started from when it holds all of it; otherwise
  // (another job changed the entry meanwhile, or this one stopped before adding everything it
  // inherited) its own vertices are merged into the entry.
  if (cache->wants(key, generation, planner.inheritedAll()) &&
      cache->offer(key, planner.roadmapSnapshot(), generation)) {
    return;
  }
  cache->extend(key, planner.ownConfigurations());
}

}  // namespace pto::server
