#include "pto/server/metrics.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>

namespace pto::server {
namespace {

::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << part << "' not in:\n" << text;
}

// The message of the std::runtime_error that `f` throws.
template <typename F>
std::string thrownMessage(F f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(MetricsTest, RendersZerosBeforeAnythingHappened) {
  const Metrics metrics;
  const std::string text = metrics.renderPrometheus();
  EXPECT_TRUE(contains(text, "# HELP pto_jobs_submitted_total "));
  EXPECT_TRUE(contains(text,
                       "# TYPE pto_jobs_submitted_total counter\n"
                       "pto_jobs_submitted_total 0\n"));
  EXPECT_TRUE(contains(text, "# TYPE pto_jobs gauge\n"));
  for (const char* state : {"queued", "running", "done", "cancelled", "failed"}) {
    EXPECT_TRUE(contains(text, "pto_jobs{state=\"" + std::string(state) + "\"} 0\n"));
  }
  EXPECT_TRUE(contains(text, "pto_jobs_finished_total{state=\"done\"} 0\n"));
  EXPECT_TRUE(contains(text, "pto_active_streams 0\n"));
  EXPECT_TRUE(contains(text, "pto_scenes_stored 0\n"));
  EXPECT_TRUE(contains(text, "# TYPE pto_rpcs_total counter\n"));
  EXPECT_EQ(text.find("pto_rpcs_total{"), std::string::npos);
}

TEST(MetricsTest, RendersCountersAfterCalls) {
  Metrics metrics;
  metrics.jobSubmitted();
  metrics.jobSubmitted();
  metrics.jobSubmitted();
  metrics.jobRejected();
  metrics.jobFinished("done", 1.5, 1000);
  metrics.jobFinished("done", 0.25, 500);
  metrics.jobFinished("cancelled", -1.0, 7);  // a negative duration counts as 0
  metrics.improvementSent();
  metrics.improvementSent();
  metrics.streamOpened();
  metrics.streamOpened();
  metrics.streamClosed();
  metrics.rpcFinished("pto.v1.PlannerService/SubmitJob", 0);
  metrics.rpcFinished("pto.v1.PlannerService/SubmitJob", 0);
  metrics.rpcFinished("pto.v1.PlannerService/SubmitJob", 8);
  metrics.rpcFinished("pto.v1.SceneService/GetScene", 5);
  metrics.rpcFinished("pto.v1.SceneService/GetScene", 99);

  const std::string text = metrics.renderPrometheus();
  EXPECT_TRUE(contains(text, "\npto_jobs_submitted_total 3\n"));
  EXPECT_TRUE(contains(text, "\npto_jobs_rejected_total 1\n"));
  EXPECT_TRUE(contains(text, "\npto_jobs_finished_total{state=\"done\"} 2\n"));
  EXPECT_TRUE(contains(text, "\npto_jobs_finished_total{state=\"cancelled\"} 1\n"));
  EXPECT_TRUE(contains(text, "\npto_jobs_finished_total{state=\"failed\"} 0\n"));
  EXPECT_TRUE(contains(text, "\npto_planning_seconds_total 1.75\n"));
  EXPECT_TRUE(contains(text, "\npto_samples_total 1507\n"));
  EXPECT_TRUE(contains(text, "\npto_improvements_sent_total 2\n"));
  EXPECT_TRUE(contains(text, "\npto_active_streams 1\n"));
  EXPECT_TRUE(contains(
      text, "\npto_rpcs_total{method=\"pto.v1.PlannerService/SubmitJob\",code=\"OK\"} 2\n"));
  EXPECT_TRUE(contains(text,
                       "\npto_rpcs_total{method=\"pto.v1.PlannerService/SubmitJob\","
                       "code=\"RESOURCE_EXHAUSTED\"} 1\n"));
  EXPECT_TRUE(contains(
      text, "\npto_rpcs_total{method=\"pto.v1.SceneService/GetScene\",code=\"NOT_FOUND\"} 1\n"));
  EXPECT_TRUE(
      contains(text, "\npto_rpcs_total{method=\"pto.v1.SceneService/GetScene\",code=\"99\"} 1\n"));
}

TEST(MetricsTest, SamplesGaugesFromTheSourceAtEveryRender) {
  Metrics metrics;
  int calls = 0;
  metrics.setGaugeSource([&calls] {
    ++calls;
    MetricsGauges gauges;
    gauges.jobs_by_state = {{"running", 2}, {"queued", 5}};
    gauges.scenes_stored = 4;
    gauges.samples_per_second = 1250.5;
    return gauges;
  });
  const std::string text = metrics.renderPrometheus();
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(contains(text, "# TYPE pto_jobs gauge\n"));
  EXPECT_TRUE(contains(text, "\npto_jobs{state=\"running\"} 2\n"));
  EXPECT_TRUE(contains(text, "\npto_jobs{state=\"queued\"} 5\n"));
  EXPECT_TRUE(contains(text, "\npto_jobs{state=\"failed\"} 0\n"));
  EXPECT_TRUE(contains(text, "# TYPE pto_scenes_stored gauge\npto_scenes_stored 4\n"));
  EXPECT_TRUE(
      contains(text, "# TYPE pto_samples_per_second gauge\npto_samples_per_second 1250.5\n"));
  (void)metrics.renderPrometheus();
  EXPECT_EQ(calls, 2);
}

TEST(MetricsTest, EscapesLabelValues) {
  Metrics metrics;
  metrics.rpcFinished("a\"b\\c\nd", 0);
  EXPECT_TRUE(contains(metrics.renderPrometheus(),
                       "pto_rpcs_total{method=\"a\\\"b\\\\c\\nd\",code=\"OK\"} 1\n"));
}

TEST(MetricsTest, EveryLineIsACommentOrASample) {
  Metrics metrics;
  metrics.jobFinished("done", 2.0, 3);
  metrics.rpcFinished("m", 3);
  const std::string text = metrics.renderPrometheus();
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    if (line.rfind("# HELP pto_", 0) == 0 || line.rfind("# TYPE pto_", 0) == 0) continue;
    EXPECT_EQ(line.rfind("pto_", 0), 0U) << line;
    EXPECT_EQ(std::count(line.begin(), line.end(), ' '), 1) << line;
  }
}

TEST(MetricsTest, CountsFromManyThreadsWhileScraped) {
  Metrics metrics;
  constexpr int kThreads = 4;
  constexpr int kCalls = 1000;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&metrics] {
      for (int i = 0; i < kCalls; ++i) {
        metrics.jobSubmitted();
        metrics.jobFinished("done", 0.5, 2);
        metrics.rpcFinished("m", 0);
      }
    });
  }
  for (int i = 0; i < 20; ++i) (void)metrics.renderPrometheus();
  for (std::thread& thread : threads) thread.join();
  const std::string text = metrics.renderPrometheus();
  const std::string total = std::to_string(kThreads * kCalls);
  EXPECT_TRUE(contains(text, "\npto_jobs_submitted_total " + total + "\n"));
  EXPECT_TRUE(contains(text, "\npto_jobs_finished_total{state=\"done\"} " + total + "\n"));
  EXPECT_TRUE(contains(text, "\npto_planning_seconds_total 2000\n"));
  EXPECT_TRUE(contains(text, "\npto_samples_total 8000\n"));
  EXPECT_TRUE(contains(text, "\npto_rpcs_total{method=\"m\",code=\"OK\"} " + total + "\n"));
}

TEST(MetricsTest, ParsesHostPort) {
  const HostPort v4 = parseHostPort("127.0.0.1:9090");
  EXPECT_EQ(v4.host, "127.0.0.1");
  EXPECT_EQ(v4.port, 9090);
  const HostPort v6 = parseHostPort("[::1]:0");
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.port, 0);
  for (const char* bad :
       {"9090", ":9090", "host:", "host:x", "host:65536", "host:-1", "::1:80", "host:80x"}) {
    EXPECT_THROW((void)parseHostPort(bad), std::invalid_argument) << bad;
  }
}

TEST(MetricsHttpServerTest, ServesMetricsAndHealth) {
  Metrics metrics;
  metrics.jobSubmitted();
  const auto server = MetricsHttpServer::start("127.0.0.1:0", metrics);
  ASSERT_GT(server->port(), 0);

  httplib::Client client("127.0.0.1", server->port());
  const auto scraped = client.Get("/metrics");
  ASSERT_TRUE(scraped) << httplib::to_string(scraped.error());
  EXPECT_EQ(scraped->status, 200);
  EXPECT_EQ(scraped->get_header_value("Content-Type").rfind("text/plain; version=0.0.4", 0), 0U);
  EXPECT_EQ(scraped->body, metrics.renderPrometheus());
  EXPECT_TRUE(contains(scraped->body, "\npto_jobs_submitted_total 1\n"));

  metrics.jobSubmitted();
  const auto again = client.Get("/metrics");
  ASSERT_TRUE(again);
  EXPECT_TRUE(contains(again->body, "\npto_jobs_submitted_total 2\n"));

  const auto health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_EQ(health->body, "ok");
}

TEST(MetricsHttpServerTest, UnknownPathIsNotFound) {
  const Metrics metrics;
  const auto server = MetricsHttpServer::start("127.0.0.1:0", metrics);
  httplib::Client client("127.0.0.1", server->port());
  const auto response = client.Get("/nothing-here");
  ASSERT_TRUE(response) << httplib::to_string(response.error());
  EXPECT_EQ(response->status, 404);
}

TEST(MetricsHttpServerTest, BadAddressThrowsNamingIt) {
  const Metrics metrics;
  for (const std::string address : {"localhost", "127.0.0.1:port", "127.0.0.1:70000", ":9090"}) {
    const std::string message =
        thrownMessage([&] { (void)MetricsHttpServer::start(address, metrics); });
    EXPECT_TRUE(contains(message, "metrics address '" + address + "'")) << message;
  }
  const std::string foreign = "192.0.2.1:0";  // TEST-NET-1, no address of this machine
  EXPECT_TRUE(contains(thrownMessage([&] { (void)MetricsHttpServer::start(foreign, metrics); }),
                       "metrics address '" + foreign + "': cannot listen"));
}

TEST(MetricsHttpServerTest, SecondServerOnTheSamePortFails) {
  const Metrics metrics;
  const auto first = MetricsHttpServer::start("127.0.0.1:0", metrics);
  const std::string address = "127.0.0.1:" + std::to_string(first->port());
  EXPECT_TRUE(contains(thrownMessage([&] { (void)MetricsHttpServer::start(address, metrics); }),
                       "metrics address '" + address + "': cannot listen"));

  // The first one still answers.
  httplib::Client client("127.0.0.1", first->port());
  const auto health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->body, "ok");
}

TEST(MetricsHttpServerTest, StopsPromptlyWhenDestroyed) {
  const Metrics metrics;
  for (int i = 0; i < 5; ++i) {
    const auto server = MetricsHttpServer::start("127.0.0.1:0", metrics);
    EXPECT_GT(server->port(), 0);
  }
}

}  // namespace
}  // namespace pto::server
