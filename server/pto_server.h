#pragma once

// The whole pto-server in one object: the scene registry (files in the data directory, or memory),
// the job manager's worker pool, SceneService and PlannerService, the standard health service
// and server reflection, TLS (and mutual TLS), bearer tokens, and the metrics endpoint. The
// binary (pto_server_main.cc) is flags, signals and this; tests run it in-process on port 0.
//
// Shutdown (SIGTERM in the binary): new calls are refused at once and health turns NOT_SERVING;
// running and queued jobs may finish within the grace period and are cancelled after it; every
// stream gets its job's final message; then the server stops.

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>

#include <grpcpp/grpcpp.h>

#include "pto/server/bearer_auth.h"
#include "pto/server/job_manager.h"
#include "pto/server/metrics.h"
#include "pto/server/planner_service.h"
#include "pto/server/postgres_job_store.h"
#include "pto/server/scene_registry.h"
#include "pto/server/scene_service.h"
#include "pto/server/server_options.h"
#include "pto/server/web/web_view.h"

namespace pto::server {

class PtoServer {
 public:
  /// Builds and starts everything. Throws std::runtime_error naming the flag or path at fault
  /// (an unreadable data directory, TLS file or token file, an address it cannot listen on).
  [[nodiscard]] static std::unique_ptr<PtoServer> start(const ServerOptions& options);
  /// Shuts down with no grace.
  ~PtoServer();
  PtoServer(const PtoServer&) = delete;
  PtoServer& operator=(const PtoServer&) = delete;

  /// The port the gRPC server listens on (the chosen one when the address asked for port 0).
  [[nodiscard]] int port() const { return port_; }
  /// The metrics endpoint's port, 0 when it is off.
  [[nodiscard]] int metricsPort() const;
  /// The web view's port, 0 when it is off.
  [[nodiscard]] int webPort() const { return web_ ? web_->port() : 0; }

  /// See above; idempotent and thread safe. Returns once the server has stopped.
  void shutdown(std::chrono::milliseconds grace);
  /// Blocks until shutdown() has finished.
  void wait();

  [[nodiscard]] JobManager& jobs() { return *jobs_; }
  [[nodiscard]] SceneRegistry& registry() { return *registry_; }
  [[nodiscard]] Metrics& metrics() { return metrics_; }

 private:
  PtoServer() = default;
  // The steps of start(), in order; each throws std::runtime_error naming the flag at fault.
  void openRegistry(const ServerOptions& options);
  void loadTokens(const ServerOptions& options);
  /// Returns the number of workers.
  int startJobs(const ServerOptions& options);
  /// The roadmap cache's files (roadmapDir: --roadmap-dir or --data-dir, unless
  /// --roadmap-cache-persist=false); null when off.
  std::shared_ptr<RoadmapStore> openRoadmapStore(const ServerOptions& options);
  /// With --database-url: the job rows replicas share (after startJobs).
  void openJobStore(const ServerOptions& options, int workers);
  /// The registry's retention (--keep-versions), pinning the versions of unfinished jobs.
  void keepVersions(const ServerOptions& options);
  void makeServices(const ServerOptions& options, int workers);
  void watchGauges();
  void startGrpc(const ServerOptions& options);
  void startMetricsEndpoint(const ServerOptions& options);
  void startWebView(const ServerOptions& options);

  std::unique_ptr<SceneRegistry> registry_;
  std::unique_ptr<BearerTokenAuthenticator> auth_;
  Metrics metrics_;
  std::shared_ptr<RoadmapCache> roadmap_cache_;  ///< null with --roadmap-cache-mb 0
  std::unique_ptr<JobManager> jobs_;
  std::unique_ptr<PostgresJobStore> job_store_;  ///< null without --database-url
  std::unique_ptr<SceneServiceImpl> scene_service_;
  std::unique_ptr<PlannerServiceImpl> planner_service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<MetricsHttpServer> metrics_http_;
  std::unique_ptr<WebView> web_;
  int port_ = 0;

  std::mutex shutdown_mutex_;  // serializes shutdown()
  bool stopped_ = false;       // guarded by shutdown_mutex_
  std::mutex stopped_mutex_;
  std::condition_variable stopped_cv_;
  bool stopped_signal_ = false;  // guarded by stopped_mutex_
};

}  // namespace pto::server
