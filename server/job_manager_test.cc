#include "pto/server/job_manager.h"

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "pto/io/scene_file.h"

namespace pto::server {
namespace {

using std::chrono::milliseconds;

std::shared_ptr<const core::Problem> sceneProblem(const std::string& file, double time_budget,
                                                  std::uint64_t iterations) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + file);
  scene.planner.time_budget = time_budget;
  scene.planner.max_iterations = iterations;
  return core::Problem::create(scene);
}

/// A job that only stops when cancelled.
std::shared_ptr<const core::Problem> endlessProblem() { return sceneProblem("doors.json", 0.0, 0); }

TEST(JobManager, RunsAJobToACompleteTree) {
  JobManager manager(JobManager::Options{});
  auto job = manager.submit(sceneProblem("corridor.json", 0.0, 600), "robot-7");
  ASSERT_TRUE(job);
  ASSERT_TRUE(job->waitFinished(milliseconds(60000)));
  const JobSnapshot s = job->snapshot();
  EXPECT_EQ(s.state, JobState::kDone);
  EXPECT_EQ(s.meta.label, "robot-7");
  ASSERT_TRUE(s.result);
  EXPECT_EQ(s.result->status, core::PlanStatus::kComplete);
  ASSERT_TRUE(s.best);
  EXPECT_TRUE(s.best->complete());
  EXPECT_GE(s.improvements, 1U);
  EXPECT_EQ(manager.find(job->id()), job);
  EXPECT_EQ(manager.find("job-unknown"), nullptr);
}

// A cached roadmap made for another problem (only a crafted roadmap file could hold one) is not
// started from: the job plans cold and completes, never tripping the planner's demands.
TEST(JobManager, ACachedRoadmapOfAnotherProblemIsNotStartedFrom) {
  JobManager::Options options;
  options.roadmap_cache = std::make_shared<RoadmapCache>(64u << 20);
  const auto problem = sceneProblem("corridor.json", 0.0, 300);
  core::RoadmapSnapshot foreign;
  foreign.hypothesis_count = static_cast<int>(problem->hypotheses().size()) + 1;
  foreign.dimension = 3;
  foreign.vertices.resize(1);
  foreign.vertices[0].configuration = {1.0, 1.0, 0.0};
  options.roadmap_cache->offer("corridor\n1\n", std::make_shared<const core::RoadmapSnapshot>(foreign));
  JobManager manager(options);
  JobMetadata meta;
  meta.roadmap_key = "corridor\n1\n";
  auto job = manager.submit(problem, std::move(meta));
  ASSERT_TRUE(job);
  ASSERT_TRUE(job->waitFinished(milliseconds(60000)));
  const JobSnapshot s = job->snapshot();
  EXPECT_EQ(s.state, JobState::kDone) << s.message;
  ASSERT_TRUE(s.result);
  EXPECT_EQ(s.result->status, core::PlanStatus::kComplete);
  EXPECT_EQ(options.roadmap_cache->stats().vertices_reused, 1u);  // handed out, then refused
}

TEST(JobManager, CancellingARunningJobStopsItsPlanner) {
  JobManager manager(JobManager::Options{});
  auto job = manager.submit(endlessProblem());
  ASSERT_TRUE(job);
  while (job->snapshot().state == JobState::kQueued) std::this_thread::sleep_for(milliseconds(5));
  std::this_thread::sleep_for(milliseconds(300));
  const auto cancelled_at = std::chrono::steady_clock::now();
  EXPECT_TRUE(manager.cancel(job->id(), "operator"));
  ASSERT_TRUE(job->waitFinished(milliseconds(10000)));
  const double stop_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - cancelled_at).count();
  const JobSnapshot s = job->snapshot();
  EXPECT_EQ(s.state, JobState::kCancelled);
  EXPECT_EQ(s.message, "operator");
  ASSERT_TRUE(s.result);
  EXPECT_EQ(s.result->termination, core::Termination::kCancelled);
  EXPECT_GT(s.result->stats.iterations, 0U);
  std::printf("cancelled job stopped %.3f s after the cancel (elapsed %.3f s)\n", stop_seconds,
              s.result->stats.elapsed);
  EXPECT_FALSE(manager.cancel("job-unknown"));
}

TEST(JobManager, RefusesJobsBeyondTheQueueLimitAndCancelsQueuedOnes) {
  JobManager::Options options;
  options.workers = 1;
  options.max_queued = 1;
  JobManager manager(options);
  auto running = manager.submit(endlessProblem());
  ASSERT_TRUE(running);
  while (running->snapshot().state == JobState::kQueued) std::this_thread::sleep_for(milliseconds(5));
  auto queued = manager.submit(endlessProblem());
  ASSERT_TRUE(queued);
  EXPECT_EQ(manager.submit(endlessProblem()), nullptr);  // the queue is full
  EXPECT_EQ(manager.queued(), 1U);
  queued->cancel("not needed");
  EXPECT_EQ(queued->snapshot().state, JobState::kCancelled);
  running->cancel("done testing");
  ASSERT_TRUE(running->waitFinished(milliseconds(10000)));
  EXPECT_EQ(manager.list(JobState::kCancelled).size(), 2U);
}

TEST(JobManager, ListenersSeeEveryImprovementAsTheLatestSnapshot) {
  JobManager manager(JobManager::Options{});
  std::atomic<int> calls{0};
  std::atomic<std::uint64_t> last_improvements{0};
  std::atomic<bool> monotone{true};
  auto job = manager.submit(sceneProblem("doors.json", 0.0, 800));
  ASSERT_TRUE(job);
  const int id = job->addListener([&] {
    ++calls;
    const std::uint64_t n = job->snapshot().improvements;
    if (n < last_improvements.load()) monotone = false;
    last_improvements = n;
  });
  ASSERT_TRUE(job->waitFinished(milliseconds(60000)));
  job->removeListener(id);
  const JobSnapshot s = job->snapshot();
  EXPECT_GE(calls.load(), 2);
  EXPECT_TRUE(monotone.load());
  EXPECT_EQ(last_improvements.load(), s.improvements);
  EXPECT_EQ(s.state, JobState::kDone);
}

TEST(JobManager, ManySmallJobsFinishWithCompleteTrees) {
  JobManager::Options options;
  options.workers = 2;
  options.max_queued = 32;
  JobManager manager(options);
  std::vector<std::shared_ptr<Job>> jobs;
  for (int i = 0; i < 12; ++i) jobs.push_back(manager.submit(sceneProblem("corridor.json", 0.0, 300)));
  for (const auto& job : jobs) {
    ASSERT_TRUE(job);
    ASSERT_TRUE(job->waitFinished(milliseconds(60000)));
    EXPECT_EQ(job->snapshot().state, JobState::kDone);
    EXPECT_EQ(job->snapshot().result->status, core::PlanStatus::kComplete);
  }
  EXPECT_EQ(manager.list(JobState::kDone).size(), 12U);
}

TEST(JobManager, FailsAJobWhosePlannerCannotStartWithTheReason) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/corridor.json");
  scene.start = {4.0, 1.0};  // inside the wall
  JobManager manager(JobManager::Options{});
  auto job = manager.submit(core::Problem::create(scene));
  ASSERT_TRUE(job->waitFinished(milliseconds(10000)));
  const JobSnapshot s = job->snapshot();
  EXPECT_EQ(s.state, JobState::kDone);
  ASSERT_TRUE(s.result);
  EXPECT_EQ(s.result->status, core::PlanStatus::kInvalidStart);
  EXPECT_NE(s.result->message.find("collision"), std::string::npos);
}

TEST(JobManager, ShutdownCancelsRunningJobsAfterTheGracePeriod) {
  auto manager = std::make_unique<JobManager>(JobManager::Options{});
  auto endless = manager->submit(endlessProblem());
  auto quick = manager->submit(sceneProblem("corridor.json", 0.0, 200));
  manager->shutdown(milliseconds(2000));
  EXPECT_EQ(endless->snapshot().state, JobState::kCancelled);
  EXPECT_EQ(endless->snapshot().message, "the server is shutting down");
  EXPECT_EQ(quick->snapshot().state, JobState::kDone);
  EXPECT_EQ(manager->submit(endlessProblem()), nullptr);  // no longer accepting
}

TEST(JobManager, TheHistoryDropsTheOldestFinishedJobsTreesPastItsMemoryBound) {
  // Room for about two doors trees: the third finished job's tree pushes the first one's out.
  const auto problem = sceneProblem("doors.json", 0.0, 300);
  std::size_t tree_bytes = 0;
  {
    JobManager probe(JobManager::Options{});
    auto job = probe.submit(problem);
    ASSERT_TRUE(job->waitFinished(milliseconds(60000)));
    ASSERT_TRUE(job->snapshot().best);
    tree_bytes = approximateBytes(*job->snapshot().best);
  }
  ASSERT_GT(tree_bytes, 1000u);
  JobManager::Options options;
  options.workers = 1;
  options.max_finished_tree_bytes = tree_bytes * 5 / 2;
  JobManager manager(options);
  std::vector<std::shared_ptr<Job>> jobs;
  for (int i = 0; i < 4; ++i) {
    jobs.push_back(manager.submit(problem));
    ASSERT_TRUE(jobs.back()->waitFinished(milliseconds(60000)));
  }
  // finished() runs just after the final state: wait until the fourth has been accounted.
  for (int i = 0; i < 1000 && jobs[1]->snapshot().best; ++i) std::this_thread::sleep_for(milliseconds(5));
  EXPECT_FALSE(jobs[0]->snapshot().best);
  EXPECT_TRUE(jobs[0]->snapshot().tree_dropped);
  EXPECT_FALSE(jobs[1]->snapshot().best);
  EXPECT_TRUE(jobs[2]->snapshot().best);
  EXPECT_TRUE(jobs[3]->snapshot().best);
  EXPECT_FALSE(jobs[3]->snapshot().tree_dropped);
  // The records stay, with their results.
  EXPECT_EQ(manager.find(jobs[0]->id()), jobs[0]);
  EXPECT_TRUE(jobs[0]->snapshot().result);
}

}  // namespace
}  // namespace pto::server
