#pragma once

// The service's metrics in the Prometheus text exposition format (version 0.0.4), and a small
// embedded HTTP server that serves them.
//
// Counters live in Metrics and are bumped by the services as things happen; gauges that describe
// the current state (jobs by state, stored scenes, planning throughput) are sampled from a source
// function at scrape time, so they can never drift from the job manager and the registry. Every
// name is prefixed pto_. cpp-httplib stays inside metrics.cc.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "pto/server/roadmap_cache.h"

namespace pto::server {

/// The gauges, sampled at scrape time.
struct MetricsGauges {
  /// "queued", "running", "done", "cancelled", "failed" -> number of jobs (states missing here
  /// are reported as 0).
  std::map<std::string, std::uint64_t> jobs_by_state;
  std::uint64_t scenes_stored = 0;
  double samples_per_second = 0.0;  ///< summed over the running jobs
  RoadmapCache::Stats roadmap_cache;  ///< all zero without a cache
};

/// The service's counters. Thread safe: the unlabelled counters are atomics, the labelled ones
/// sit behind one mutex. Not copyable or movable (services hold references to it).
class Metrics {
 public:
  Metrics() = default;
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  void jobSubmitted();
  /// A submission refused because the queue was full.
  void jobRejected();
  /// A job ended in `state` ("done", "cancelled", "failed") after `planning_seconds` of planning
  /// and `samples` samples.
  void jobFinished(const std::string& state, double planning_seconds, std::uint64_t samples);
  void improvementSent();
  /// WatchJob streams: the active_streams gauge goes up and down with these.
  void streamOpened();
  void streamClosed();
  /// The web view's live event streams (job pages): open, closed, refused at the limit.
  void webConnectionOpened();
  void webConnectionClosed();
  void webConnectionRefused();
  /// One finished RPC; `method` is e.g. "pto.v1.PlannerService/SubmitJob", `grpc_code` a
  /// grpc::StatusCode (rendered by its name, "OK", "NOT_FOUND", ...).
  void rpcFinished(const std::string& method, int grpc_code);

  /// Called at every renderPrometheus(), on the scraping thread, so it must be thread safe. An
  /// exception it throws propagates out of renderPrometheus().
  void setGaugeSource(std::function<MetricsGauges()> source);

  /// Every metric with its HELP and TYPE lines, in a fixed order.
  [[nodiscard]] std::string renderPrometheus() const;

 private:
  std::atomic<std::uint64_t> jobs_submitted_{0};
  std::atomic<std::uint64_t> jobs_rejected_{0};
  std::atomic<std::uint64_t> samples_{0};
  std::atomic<std::uint64_t> improvements_sent_{0};
  std::atomic<std::int64_t> active_streams_{0};
  std::atomic<std::int64_t> web_live_{0};
  std::atomic<std::uint64_t> web_refused_{0};

  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> jobs_finished_;  ///< by state
  double planning_seconds_ = 0.0;
  std::map<std::pair<std::string, int>, std::uint64_t> rpcs_;  ///< by (method, code)
  std::shared_ptr<const std::function<MetricsGauges()>> gauge_source_;
};

/// "host:port" split into its parts; an IPv6 host is written in brackets ("[::1]:9090") and
/// returned without them.
struct HostPort {
  std::string host;
  int port = 0;
};

/// Throws std::invalid_argument saying what is wrong (without naming the address; callers do).
[[nodiscard]] HostPort parseHostPort(const std::string& address);

/// Serves GET /metrics (Content-Type "text/plain; version=0.0.4; charset=utf-8") and GET /healthz
/// ("ok") on its own thread; every other path is 404. Not copyable or movable.
class MetricsHttpServer {
 public:
  /// Listens on `address` ("host:port"; port 0 picks a free one, see port()). `metrics` must
  /// outlive the server. Throws std::runtime_error naming the address when it is malformed or
  /// cannot be bound (also when another process already listens on it).
  [[nodiscard]] static std::unique_ptr<MetricsHttpServer> start(const std::string& address,
                                                                const Metrics& metrics);

  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;
  /// Stops listening and joins the server's thread.
  ~MetricsHttpServer();

  /// The bound port (the chosen one when the address asked for port 0).
  [[nodiscard]] int port() const;

 private:
  struct Impl;
  explicit MetricsHttpServer(std::unique_ptr<Impl> impl);

  std::unique_ptr<Impl> impl_;
};

}  // namespace pto::server
