#include "pto/server/pto_server.h"

#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include "pto/core/base/log.h"
#include "pto/io/read_file.h"
#include "pto/server/file_scene_registry.h"
#include "pto/server/in_memory_scene_registry.h"

namespace pto::server {
namespace {

std::string readFile(const std::string& path, const std::string& flag) {
  std::optional<std::string> text = io::readWholeFile(path);
  if (!text) throw std::runtime_error(flag + ": cannot read '" + path + "'");
  if (text->empty()) throw std::runtime_error(flag + ": '" + path + "' is empty");
  return std::move(*text);
}

std::shared_ptr<grpc::ServerCredentials> credentials(const ServerOptions& o) {
  if (o.tls_cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back(
      {readFile(o.tls_key, "--tls-key"), readFile(o.tls_cert, "--tls-cert")});
  if (!o.tls_client_ca.empty()) {
    ssl.pem_root_certs = readFile(o.tls_client_ca, "--tls-client-ca");
    ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  } else {
    ssl.client_certificate_request = GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE;
  }
  return grpc::SslServerCredentials(ssl);
}

}  // namespace

// The web view (--web-address) on the server's jobs, scenes, tokens and TLS files.
void PtoServer::startWebView(const ServerOptions& options, const JobLimits& limits) {
  WebView::Options web;
  web.address = options.web_address;
  web.tls_cert = options.tls_cert;
  web.tls_key = options.tls_key;
  web.tls_client_ca = options.tls_client_ca;
  web.auth = auth_.get();
  web.max_live_connections = options.web_max_connections;
  web.api.limits = limits;
  web.api.metrics = &metrics_;
  try {
    web_ = WebView::start(web, *jobs_, *registry_, metrics_);
  } catch (const std::exception& e) {
    server_->Shutdown();
    throw std::runtime_error(std::string("--web-address: ") + e.what());
  }
}

namespace {

// How long the streams may take, after their jobs have ended, to deliver their final messages.
constexpr std::chrono::seconds kDrainTime{5};

}  // namespace

std::unique_ptr<PtoServer> PtoServer::start(const ServerOptions& options) {
  std::unique_ptr<PtoServer> s(new PtoServer());

  if (options.data_dir.empty()) {
    s->registry_ = std::make_unique<InMemorySceneRegistry>();
  } else {
    auto opened = FileSceneRegistry::open(options.data_dir);
    if (!opened) throw std::runtime_error("--data-dir: " + opened.error().toString());
    const FileSceneRegistry::LoadReport& report = opened.value()->loadReport();
    for (const std::string& problem : report.skipped) {
      core::log::warn("event=scene_file_skipped " + problem);
    }
    s->registry_ = std::move(opened).value();
    core::log::info("event=scenes_loaded dir=" + options.data_dir +
                    " scenes=" + std::to_string(s->registry_->size()));
  }
  if (!options.token_file.empty()) {
    try {
      s->auth_ = std::make_unique<BearerTokenAuthenticator>(
          BearerTokenAuthenticator::fromFile(options.token_file));
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("--token-file: ") + e.what());
    }
  }

  JobManager::Options jobs;
  jobs.workers = options.workers > 0 ? options.workers
                                     : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs.max_queued = options.max_queued;
  Metrics* metrics = &s->metrics_;
  jobs.on_finished = [metrics](const JobSnapshot& snapshot) {
    metrics->jobFinished(toString(snapshot.state), snapshot.runSeconds(),
                         snapshot.progress.iterations);
  };
  s->jobs_ = std::make_unique<JobManager>(jobs);

  PlannerServiceImpl::Options planner;
  planner.limits.max_seconds = options.max_job_seconds;
  planner.limits.max_vertices = options.max_job_vertices;
  planner.limits.max_memory_mb = options.max_job_memory_mb;
  planner.auth = s->auth_.get();
  planner.metrics = metrics;
  s->scene_service_ = std::make_unique<SceneServiceImpl>(*s->registry_, s->auth_.get(), metrics);
  s->planner_service_ = std::make_unique<PlannerServiceImpl>(*s->jobs_, *s->registry_, planner);

  JobManager* job_manager = s->jobs_.get();
  SceneRegistry* registry = s->registry_.get();
  s->metrics_.setGaugeSource([job_manager, registry] {
    MetricsGauges g;
    for (const char* state : {"queued", "running", "done", "cancelled", "failed"}) {
      g.jobs_by_state[state] = 0;
    }
    for (const JobSnapshot& snapshot : job_manager->list()) {
      ++g.jobs_by_state[toString(snapshot.state)];
      if (snapshot.state == JobState::kRunning && snapshot.progress.elapsed > 0.0) {
        g.samples_per_second +=
            static_cast<double>(snapshot.progress.iterations) / snapshot.progress.elapsed;
      }
    }
    g.scenes_stored = registry->size();
    return g;
  });

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, credentials(options), &s->port_);
  const int max_bytes = options.max_message_mb * 1024 * 1024;
  builder.SetMaxReceiveMessageSize(max_bytes);
  builder.SetMaxSendMessageSize(max_bytes);
  builder.RegisterService(s->scene_service_.get());
  builder.RegisterService(s->planner_service_.get());
  s->server_ = builder.BuildAndStart();
  if (s->server_ == nullptr || s->port_ == 0) {
    throw std::runtime_error("--listen: cannot listen on '" + options.listen + "'");
  }
  s->server_->GetHealthCheckService()->SetServingStatus(true);

  if (!options.metrics_address.empty()) {
    try {
      s->metrics_http_ = MetricsHttpServer::start(options.metrics_address, s->metrics_);
    } catch (const std::exception& e) {
      s->server_->Shutdown();
      throw std::runtime_error(std::string("--metrics-address: ") + e.what());
    }
  }
  if (!options.web_address.empty()) s->startWebView(options, planner.limits);
  core::log::info("event=server_started port=" + std::to_string(s->port_) +
                  " workers=" + std::to_string(jobs.workers) +
                  " tls=" + (options.tls_cert.empty() ? "off" : options.tls_client_ca.empty() ? "on" : "mutual") +
                  " auth=" + (s->auth_ ? "bearer" : "off"));
  return s;
}

PtoServer::~PtoServer() { shutdown(std::chrono::milliseconds(0)); }

int PtoServer::metricsPort() const { return metrics_http_ ? metrics_http_->port() : 0; }

void PtoServer::shutdown(std::chrono::milliseconds grace) {
  const std::lock_guard<std::mutex> lock(shutdown_mutex_);
  if (stopped_) return;
  stopped_ = true;
  core::log::info("event=server_stopping grace_ms=" + std::to_string(grace.count()));
  if (server_) server_->GetHealthCheckService()->SetServingStatus(false);
  // Jobs first: no new ones are accepted (UNAVAILABLE), running and queued ones may finish
  // within the grace period and are cancelled after it, and each stream sends its job's final
  // message as the job ends.
  if (jobs_) jobs_->shutdown(grace);
  if (server_) {
    // Then the server: the streams send their final messages and finish (given up to
    // kDrainTime), then calls still open are cancelled and new ones refused.
    const auto drain_end = std::chrono::steady_clock::now() + kDrainTime;
    while (planner_service_->openStreams() > 0 && std::chrono::steady_clock::now() < drain_end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  }
  metrics_http_.reset();
  web_.reset();
  core::log::info("event=server_stopped");
  {
    const std::lock_guard<std::mutex> signal(stopped_mutex_);
    stopped_signal_ = true;
  }
  stopped_cv_.notify_all();
}

void PtoServer::wait() {
  std::unique_lock<std::mutex> lock(stopped_mutex_);
  stopped_cv_.wait(lock, [&] { return stopped_signal_; });
}

}  // namespace pto::server
