#include "pto/server/pto_server.h"

#include <optional>
#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/server_builder_option.h>

#include "pto/core/base/limits.h"
#include "pto/core/base/log.h"
#include "pto/io/read_file.h"
#include "pto/server/reflection_guard.h"
#include "pto/server/request_limits.h"
#include "pto/server/file_scene_registry.h"
#include "pto/server/in_memory_scene_registry.h"
#include "pto/server/postgres_scene_registry.h"
#include "pto/server/scene_diff.h"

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

// Server reflection on or off for one builder. Linking gRPC's reflection library registers its
// plugin for every server of the process; this option removes it, or makes sure it is there.
class ReflectionOption final : public grpc::ServerBuilderOption {
 public:
  explicit ReflectionOption(bool on) : on_(on) {}
  void UpdateArguments(grpc::ChannelArguments* /*args*/) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    const auto reflection = [](const std::unique_ptr<grpc::ServerBuilderPlugin>& plugin) {
      return plugin->name() == grpc::reflection::ProtoServerReflectionPlugin().name();
    };
    plugins->erase(std::remove_if(plugins->begin(), plugins->end(), reflection), plugins->end());
    if (on_) plugins->push_back(std::make_unique<grpc::reflection::ProtoServerReflectionPlugin>());
  }

 private:
  const bool on_;
};

// "open", "off" or "token" (the default: open without tokens, token with them).
std::string reflectionMode(const ServerOptions& o) {
  if (!o.reflection.empty()) return o.reflection;
  return o.token_file.empty() ? "open" : "token";
}

bool reflectionOn(const ServerOptions& o) { return reflectionMode(o) != "off"; }

pto::v1::ServerInfo serverInfo(const ServerOptions& o, int workers) {
  namespace core_limits = core::limits;
  pto::v1::ServerInfo info;
  info.set_version(PTO_VERSION);
  pto::v1::ServerLimits& l = *info.mutable_limits();
  l.set_max_hypotheses(core_limits::kMaxHypotheses);
  l.set_max_objects(core_limits::kMaxObjects);
  l.set_max_states_per_object(core_limits::kMaxStatesPerObject);
  l.set_max_solids(core_limits::kMaxSolids);
  l.set_max_goals(core_limits::kMaxGoals);
  l.set_max_name_length(core_limits::kMaxNameLength);
  l.set_max_description_length(core_limits::kMaxDescriptionLength);
  l.set_max_message_bytes(static_cast<std::uint64_t>(o.max_message_mb) << 20);
  l.set_max_label_length(limits::kMaxLabelLength);
  l.set_max_parameters(limits::kMaxParameters);
  l.set_max_parameter_key_length(limits::kMaxParameterKeyLength);
  l.set_max_parameter_value_length(limits::kMaxParameterValueLength);
  l.set_max_job_id_length(limits::kMaxJobIdLength);
  l.set_max_scene_id_length(kMaxSceneIdLength);
  l.set_max_job_seconds(o.max_job_seconds);
  l.set_max_job_vertices(o.max_job_vertices);
  l.set_max_job_memory_mb(o.max_job_memory_mb);
  l.set_max_queued(static_cast<std::uint32_t>(o.max_queued));
  l.set_workers(static_cast<std::uint32_t>(workers));
  l.set_job_history(static_cast<std::uint32_t>(o.job_history));
  l.set_keep_versions(static_cast<std::uint32_t>(o.keep_versions));
  pto::v1::ServerFeatures& f = *info.mutable_features();
  f.set_bearer_tokens(!o.token_file.empty());
  f.set_tls(!o.tls_cert.empty());
  f.set_mutual_tls(!o.tls_client_ca.empty());
  f.set_reflection(reflectionOn(o));
  f.set_persistent_scenes(!o.data_dir.empty() || !o.database_url.empty());
  f.set_metrics(!o.metrics_address.empty());
  return info;
}

// How long the streams may take, after their jobs have ended, to deliver their final messages.
constexpr std::chrono::seconds kDrainTime{5};

/// What a job may take at most (--max-job-*): for the gRPC service and the web view alike.
JobLimits jobLimits(const ServerOptions& options) {
  JobLimits limits;
  limits.max_seconds = options.max_job_seconds;
  limits.max_vertices = options.max_job_vertices;
  limits.max_memory_mb = options.max_job_memory_mb;
  return limits;
}

}  // namespace

// The web view (--web-address) on the server's jobs, scenes, tokens and TLS files.
void PtoServer::startWebView(const ServerOptions& options) {
  if (options.web_address.empty()) return;
  WebView::Options web;
  web.address = options.web_address;
  web.tls_cert = options.tls_cert;
  web.tls_key = options.tls_key;
  web.tls_client_ca = options.tls_client_ca;
  web.auth = auth_.get();
  web.max_live_connections = options.web_max_connections;
  web.api.limits = jobLimits(options);
  web.api.metrics = &metrics_;
  web.api.store = job_store_.get();
  try {
    web_ = WebView::start(web, *jobs_, *registry_, metrics_);
  } catch (const std::exception& e) {
    server_->Shutdown();
    throw std::runtime_error(std::string("--web-address: ") + e.what());
  }
}

std::unique_ptr<PtoServer> PtoServer::start(const ServerOptions& options) {
  std::unique_ptr<PtoServer> s(new PtoServer());
  s->openRegistry(options);
  s->loadTokens(options);
  const int workers = s->startJobs(options);
  s->openJobStore(options, workers);
  s->keepVersions(options);
  s->makeServices(options, workers);
  s->watchGauges();
  s->startGrpc(options);
  s->startMetricsEndpoint(options);
  s->startWebView(options);
  core::log::info("event=server_started port=" + std::to_string(s->port_) +
                  " workers=" + std::to_string(workers) +
                  " tls=" + (options.tls_cert.empty() ? "off" : options.tls_client_ca.empty() ? "on" : "mutual") +
                  " auth=" + (s->auth_ ? "bearer" : "off"));
  return s;
}

void PtoServer::openRegistry(const ServerOptions& options) {
  if (!options.database_url.empty()) {
    auto opened = PostgresSceneRegistry::open(options.database_url);
    if (!opened) throw std::runtime_error("--database-url: " + opened.error().message);
    registry_ = std::move(opened).value();
    core::log::info("event=scenes_loaded store=postgresql scenes=" +
                    std::to_string(registry_->size()));
    return;
  }
  if (options.data_dir.empty()) {
    registry_ = std::make_unique<InMemorySceneRegistry>();
    return;
  }
  auto opened = FileSceneRegistry::open(options.data_dir);
  if (!opened) throw std::runtime_error("--data-dir: " + opened.error().toString());
  const FileSceneRegistry::LoadReport& report = opened.value()->loadReport();
  for (const std::string& problem : report.skipped) {
    core::log::warn("event=scene_file_skipped " + problem);
  }
  registry_ = std::move(opened).value();
  core::log::info("event=scenes_loaded dir=" + options.data_dir +
                  " scenes=" + std::to_string(registry_->size()));
}

void PtoServer::keepVersions(const ServerOptions& options) {
  VersionRetention retention;
  retention.keep_versions = options.keep_versions;
  // A version a queued or running job plans on stays readable (GetScene, ListJobs' scene refs).
  const JobManager* jobs = jobs_.get();
  retention.pinned = [jobs](const std::string& id, std::int64_t version) {
    for (const JobSnapshot& job : jobs->list()) {
      if (!isFinal(job.state) && job.meta.scene_id == id && job.meta.scene_version == version) {
        return true;
      }
    }
    return false;
  };
  registry_->setRetention(std::move(retention));
}

void PtoServer::loadTokens(const ServerOptions& options) {
  if (options.token_file.empty()) return;
  try {
    auth_ = std::make_unique<BearerTokenAuthenticator>(
        BearerTokenAuthenticator::fromFile(options.token_file));
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("--token-file: ") + e.what());
  }
}

std::shared_ptr<RoadmapStore> PtoServer::openRoadmapStore(const ServerOptions& options) {
  RoadmapStore::Options store;
  store.dir = roadmapDir(options);
  if (store.dir.empty()) return nullptr;
  const std::string flag = options.roadmap_dir.empty() ? "--data-dir" : "--roadmap-dir";
  store.max_bytes = options.roadmap_cache_disk_mb << 20;
  store.build = PTO_VERSION;
  const SceneRegistry* registry = registry_.get();  // outlives the cache (member order)
  store.digest = [registry](const std::string& id,
                            std::int64_t version) -> std::optional<std::string> {
    const RegistryResult<StoredScene> scene = registry->get(id, version);
    if (!scene) return std::nullopt;
    return scene.value().record.digest;
  };
  try {
    std::shared_ptr<RoadmapStore> opened = RoadmapStore::open(std::move(store));
    const RoadmapStore::Stats s = opened->stats();
    core::log::info("event=roadmap_files_found dir=" + roadmapDir(options) +
                    " files=" + std::to_string(s.files) +
                    " bytes=" + std::to_string(s.disk_bytes) +
                    " refused=" + std::to_string(s.load_failures));
    return opened;
  } catch (const std::exception& e) {
    throw std::runtime_error(flag + ": " + e.what());
  }
}

int PtoServer::startJobs(const ServerOptions& options) {
  JobManager::Options jobs;
  jobs.workers = options.workers > 0 ? options.workers
                                     : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs.max_queued = options.max_queued;
  jobs.max_finished = options.job_history;
  jobs.max_finished_tree_bytes = options.job_history_mb << 20;
  if (options.roadmap_cache_mb > 0) {
    // A miss reads the diffs it was not told of from the registry (another replica's PutScene,
    // or one before a restart).
    const SceneRegistry* registry = registry_.get();  // outlives the cache (member order)
    RoadmapCache::DiffSource diffs = [registry](const std::string& id, std::int64_t version) {
      return previousVersionDiff(*registry, id, version);
    };
    roadmap_cache_ = std::make_shared<RoadmapCache>(options.roadmap_cache_mb << 20,
                                                    openRoadmapStore(options), std::move(diffs));
    jobs.roadmap_cache = roadmap_cache_;
  }
  Metrics* metrics = &metrics_;
  jobs.on_finished = [metrics](const JobSnapshot& snapshot) {
    metrics->jobFinished(toString(snapshot.state), snapshot.runSeconds(),
                         snapshot.progress.iterations);
  };
  jobs_ = std::make_unique<JobManager>(jobs);
  return jobs.workers;
}

void PtoServer::openJobStore(const ServerOptions& options, int workers) {
  if (options.database_url.empty()) return;
  PostgresJobStore::Options store;
  store.url = options.database_url;
  store.lease = std::chrono::milliseconds(static_cast<long long>(options.lease_seconds * 1000));
  store.max_queued = options.max_queued;
  store.workers = workers;
  store.job_history = options.job_history;
  store.limits = jobLimits(options);
  try {
    job_store_ = std::make_unique<PostgresJobStore>(store, *jobs_, *registry_);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("--database-url: ") + e.what());
  }
}

void PtoServer::makeServices(const ServerOptions& options, int workers) {
  PlannerServiceImpl::Options planner;
  planner.limits = jobLimits(options);
  planner.auth = auth_.get();
  planner.metrics = &metrics_;
  planner.max_page_bytes = static_cast<std::size_t>(options.max_message_mb) << 19;  // half
  planner.info = serverInfo(options, workers);
  planner.store = job_store_.get();
  if (job_store_) {
    planner.info.set_replica_id(job_store_->replicaId());
    planner.info.mutable_limits()->set_lease_seconds(options.lease_seconds);
    planner.info.mutable_features()->set_shared_jobs(true);
  }
  scene_service_ = std::make_unique<SceneServiceImpl>(*registry_, auth_.get(), &metrics_,
                                                       roadmap_cache_.get());
  planner_service_ = std::make_unique<PlannerServiceImpl>(*jobs_, *registry_, planner);
}

void PtoServer::watchGauges() {
  JobManager* job_manager = jobs_.get();
  SceneRegistry* registry = registry_.get();
  std::shared_ptr<RoadmapCache> cache = roadmap_cache_;
  metrics_.setGaugeSource([job_manager, registry, cache] {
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
    if (cache != nullptr) g.roadmap_cache = cache->stats();
    return g;
  });
}

void PtoServer::startGrpc(const ServerOptions& options) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.SetOption(std::make_unique<ReflectionOption>(reflectionOn(options)));
  if (reflectionMode(options) == "token") {
    std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> guards;
    guards.push_back(std::make_unique<ReflectionGuardFactory>(*auth_));
    builder.experimental().SetInterceptorCreators(std::move(guards));
  }
  builder.AddListeningPort(options.listen, credentials(options), &port_);
  const int max_bytes = options.max_message_mb * 1024 * 1024;
  builder.SetMaxReceiveMessageSize(max_bytes);
  builder.SetMaxSendMessageSize(max_bytes);
  builder.RegisterService(scene_service_.get());
  builder.RegisterService(planner_service_.get());
  server_ = builder.BuildAndStart();
  if (server_ == nullptr || port_ == 0) {
    throw std::runtime_error("--listen: cannot listen on '" + options.listen + "'");
  }
  server_->GetHealthCheckService()->SetServingStatus(true);
}

void PtoServer::startMetricsEndpoint(const ServerOptions& options) {
  if (options.metrics_address.empty()) return;
  try {
    metrics_http_ = MetricsHttpServer::start(options.metrics_address, metrics_);
  } catch (const std::exception& e) {
    server_->Shutdown();
    throw std::runtime_error(std::string("--metrics-address: ") + e.what());
  }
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
  if (job_store_) job_store_->beginShutdown();
  if (jobs_) jobs_->shutdown(grace);
  // The jobs the grace period did not see finish go back to the queue for another replica.
  if (job_store_) job_store_->stop();
  // The roadmaps the jobs left, on disk before the server says it stopped.
  if (roadmap_cache_) roadmap_cache_->flush();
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
