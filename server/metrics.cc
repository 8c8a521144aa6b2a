#include "pto/server/metrics.h"

#include <sys/socket.h>

#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <vector>

#include <httplib.h>

namespace pto::server {
namespace {

constexpr const char* kContentType = "text/plain; version=0.0.4; charset=utf-8";
// Scrapes are rare and cheap; two handler threads are plenty (httplib's default is 8 or more).
constexpr std::size_t kHttpThreads = 2;

// States that are always reported, as 0 when there is nothing in them, so that a dashboard's
// series exist from the first scrape.
const std::array<const char*, 5> kJobStates = {"queued", "running", "done", "cancelled", "failed"};
const std::array<const char*, 3> kFinishedStates = {"done", "cancelled", "failed"};

// grpc::StatusCode names by value, so that metrics.h and this file need no gRPC header.
const std::array<const char*, 17> kStatusCodeNames = {
    "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
    "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
    "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
    "DATA_LOSS", "UNAUTHENTICATED"};

std::string statusCodeName(int code) {
  if (code >= 0 && static_cast<std::size_t>(code) < kStatusCodeNames.size()) {
    return kStatusCodeNames[static_cast<std::size_t>(code)];
  }
  return std::to_string(code);
}

// Label values escape backslash, double quote and line feed (format 0.0.4).
std::string escapeLabelValue(const std::string& value) {
  std::string escaped;
  escaped.reserve(value.size());
  for (const char c : value) {
    if (c == '\\') {
      escaped += "\\\\";
    } else if (c == '"') {
      escaped += "\\\"";
    } else if (c == '\n') {
      escaped += "\\n";
    } else {
      escaped += c;
    }
  }
  return escaped;
}

// Floats as Go's ParseFloat reads them: shortest round-trip digits, "+Inf", "-Inf", "NaN".
std::string formatValue(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

std::string formatValue(std::uint64_t value) { return std::to_string(value); }
std::string formatValue(std::int64_t value) { return std::to_string(value); }

using Labels = std::vector<std::pair<const char*, std::string>>;

// Writes one exposition: families (HELP and TYPE lines) followed by their samples.
class Exposition {
 public:
  Exposition& family(const char* name, const char* type, const char* help) {
    name_ = name;
    text_ += std::string("# HELP ") + name + " " + help + "\n";
    text_ += std::string("# TYPE ") + name + " " + type + "\n";
    return *this;
  }

  template <typename T>
  Exposition& sample(const Labels& labels, T value) {
    text_ += name_;
    if (!labels.empty()) {
      text_ += '{';
      for (std::size_t i = 0; i < labels.size(); ++i) {
        if (i > 0) text_ += ',';
        text_ += std::string(labels[i].first) + "=\"" + escapeLabelValue(labels[i].second) + "\"";
      }
      text_ += '}';
    }
    text_ += " " + formatValue(value) + "\n";
    return *this;
  }

  template <typename T>
  Exposition& sample(T value) {
    return sample(Labels{}, value);
  }

  // One sample per entry of `by_label`, labelled `label`.
  Exposition& samples(const char* label, const std::map<std::string, std::uint64_t>& by_label) {
    for (const auto& [value, count] : by_label) sample(Labels{{label, value}}, count);
    return *this;
  }

  [[nodiscard]] std::string text() && { return std::move(text_); }

 private:
  std::string text_;
  const char* name_ = "";
};

// The map with every one of `names` present (0 where it was missing).
template <std::size_t N>
std::map<std::string, std::uint64_t> withZeros(std::map<std::string, std::uint64_t> counts,
                                               const std::array<const char*, N>& names) {
  for (const char* name : names) counts.emplace(name, 0);
  return counts;
}

void addRoadmapCache(Exposition& out, const RoadmapCache::Stats& s) {
  struct Family {
    const char* name;
    const char* type;
    const char* help;
    std::uint64_t value;
  };
  const Family families[] = {
      {"pto_roadmap_cache_hits_total", "counter",
       "Jobs that started from a cached roadmap of their scene version.", s.hits},
      {"pto_roadmap_cache_misses_total", "counter",
       "Jobs with a cache key that found no cached roadmap.", s.misses},
      {"pto_roadmap_cache_vertices_reused_total", "counter",
       "Roadmap vertices jobs started from instead of sampling and checking them.",
       s.vertices_reused},
      {"pto_roadmap_cache_rebases_total", "counter",
       "Jobs that started from an earlier scene version's roadmap, rebased onto theirs.",
       s.rebases},
      {"pto_roadmap_cache_motions_rechecked_total", "counter",
       "Roadmap motions those rebases checked again (a changed solid could reach them).",
       s.motions_rechecked},
      {"pto_roadmap_cache_motions_reused_total", "counter",
       "Roadmap motions those rebases kept from the earlier version.", s.motions_reused},
      {"pto_roadmap_cache_evictions_total", "counter",
       "Cached roadmaps dropped for --roadmap-cache-mb.", s.evictions},
      {"pto_roadmap_cache_vertices_merged_total", "counter",
       "Vertices of jobs that could not replace their entry, merged into it for later jobs.",
       s.vertices_merged},
      {"pto_roadmap_cache_merges_dropped_total", "counter",
       "Vertices not merged: the entry held its maximum of extra vertices.", s.merges_dropped},
      {"pto_roadmap_cache_loads_total", "counter",
       "Cached roadmaps loaded from the roadmap directory (--roadmap-dir).", s.store.loads},
      {"pto_roadmap_cache_load_failures_total", "counter",
       "Roadmap files refused (corrupt, truncated, foreign or stale) and removed.",
       s.store.load_failures},
      {"pto_roadmap_cache_writes_total", "counter", "Roadmap files written.", s.store.writes},
      {"pto_roadmap_cache_write_failures_total", "counter", "Roadmap files that failed to write.",
       s.store.write_failures},
      {"pto_roadmap_cache_bytes_written_total", "counter", "Bytes of roadmap files written.",
       s.store.bytes_written},
      {"pto_roadmap_cache_files_removed_total", "counter",
       "Roadmap files deleted for --roadmap-cache-disk-mb.", s.store.files_removed},
      {"pto_roadmap_cache_files", "gauge", "Roadmap files in the roadmap directory.",
       static_cast<std::uint64_t>(s.store.files)},
      {"pto_roadmap_cache_disk_bytes", "gauge", "Bytes of roadmap files in the roadmap directory.",
       static_cast<std::uint64_t>(s.store.disk_bytes)},
      {"pto_roadmap_cache_bytes", "gauge", "Approximate memory of the cached roadmaps.",
       static_cast<std::uint64_t>(s.bytes)},
      {"pto_roadmap_cache_entries", "gauge", "Cached roadmaps (scene versions).",
       static_cast<std::uint64_t>(s.entries)},
  };
  for (const Family& f : families) out.family(f.name, f.type, f.help).sample(f.value);
}

// Like httplib's default, but without SO_REUSEPORT: with it, a second server could bind a port
// that one already listens on, and the two would silently share the scrapes.
void exclusiveSocketOptions(int socket) {
  int yes = 1;
  ::setsockopt(socket, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
}

}  // namespace

void Metrics::jobSubmitted() { jobs_submitted_.fetch_add(1, std::memory_order_relaxed); }

void Metrics::jobRejected() { jobs_rejected_.fetch_add(1, std::memory_order_relaxed); }

void Metrics::jobFinished(const std::string& state, double planning_seconds,
                          std::uint64_t samples) {
  samples_.fetch_add(samples, std::memory_order_relaxed);
  // A counter never goes down: negative or NaN durations count as 0.
  const double seconds = planning_seconds > 0.0 ? planning_seconds : 0.0;
  const std::lock_guard<std::mutex> lock(mutex_);
  ++jobs_finished_[state];
  planning_seconds_ += seconds;
}

void Metrics::improvementSent() { improvements_sent_.fetch_add(1, std::memory_order_relaxed); }

void Metrics::streamOpened() { active_streams_.fetch_add(1, std::memory_order_relaxed); }

void Metrics::streamClosed() { active_streams_.fetch_sub(1, std::memory_order_relaxed); }

void Metrics::webConnectionOpened() { web_live_.fetch_add(1, std::memory_order_relaxed); }

void Metrics::webConnectionClosed() { web_live_.fetch_sub(1, std::memory_order_relaxed); }

void Metrics::webConnectionRefused() { web_refused_.fetch_add(1, std::memory_order_relaxed); }

void Metrics::rpcFinished(const std::string& method, int grpc_code) {
  const std::lock_guard<std::mutex> lock(mutex_);
  ++rpcs_[{method, grpc_code}];
}

void Metrics::setGaugeSource(std::function<MetricsGauges()> source) {
  auto shared =
      source ? std::make_shared<const std::function<MetricsGauges()>>(std::move(source)) : nullptr;
  const std::lock_guard<std::mutex> lock(mutex_);
  gauge_source_ = std::move(shared);
}

std::string Metrics::renderPrometheus() const {
  std::map<std::string, std::uint64_t> finished;
  double planning_seconds = 0.0;
  std::map<std::pair<std::string, int>, std::uint64_t> rpcs;
  std::shared_ptr<const std::function<MetricsGauges()>> source;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    finished = jobs_finished_;
    planning_seconds = planning_seconds_;
    rpcs = rpcs_;
    source = gauge_source_;
  }
  // The source asks the job manager and the registry: call it without holding our lock.
  const MetricsGauges gauges = source ? (*source)() : MetricsGauges{};

  Exposition out;
  out.family("pto_jobs", "gauge", "Jobs known to the job manager, by state.")
      .samples("state", withZeros(gauges.jobs_by_state, kJobStates));
  out.family("pto_jobs_submitted_total", "counter", "Jobs accepted for planning.")
      .sample(jobs_submitted_.load(std::memory_order_relaxed));
  out.family("pto_jobs_rejected_total", "counter", "Jobs refused because the queue was full.")
      .sample(jobs_rejected_.load(std::memory_order_relaxed));
  out.family("pto_jobs_finished_total", "counter", "Jobs that ended, by final state.")
      .samples("state", withZeros(std::move(finished), kFinishedStates));
  out.family("pto_planning_seconds_total", "counter", "Seconds spent planning by finished jobs.")
      .sample(planning_seconds);
  out.family("pto_samples_total", "counter", "Roadmap samples drawn by finished jobs.")
      .sample(samples_.load(std::memory_order_relaxed));
  out.family("pto_samples_per_second", "gauge", "Sampling rate summed over the running jobs.")
      .sample(gauges.samples_per_second);
  out.family("pto_improvements_sent_total", "counter",
             "Better path trees sent to watching clients.")
      .sample(improvements_sent_.load(std::memory_order_relaxed));
  out.family("pto_active_streams", "gauge", "Open Plan and WatchJob streams.")
      .sample(active_streams_.load(std::memory_order_relaxed));
  out.family("pto_web_live_connections", "gauge", "Open event streams of the web view's job pages.")
      .sample(web_live_.load(std::memory_order_relaxed));
  out.family("pto_web_connections_refused_total", "counter",
             "Web view event streams refused at the --web-max-connections limit.")
      .sample(web_refused_.load(std::memory_order_relaxed));
  out.family("pto_scenes_stored", "gauge", "Scenes in the scene registry.")
      .sample(gauges.scenes_stored);
  addRoadmapCache(out, gauges.roadmap_cache);
  out.family("pto_rpcs_total", "counter", "Finished RPCs, by method and status code.");
  for (const auto& [key, count] : rpcs) {
    out.sample(Labels{{"method", key.first}, {"code", statusCodeName(key.second)}}, count);
  }
  return std::move(out).text();
}

HostPort parseHostPort(const std::string& address) {
  const auto colon = address.rfind(':');
  if (colon == std::string::npos) throw std::invalid_argument("expected host:port");
  HostPort parsed;
  parsed.host = address.substr(0, colon);
  if (parsed.host.size() >= 2 && parsed.host.front() == '[' && parsed.host.back() == ']') {
    parsed.host = parsed.host.substr(1, parsed.host.size() - 2);
  } else if (parsed.host.find(':') != std::string::npos) {
    throw std::invalid_argument("an IPv6 host must be written in brackets, e.g. [::1]:9090");
  }
  if (parsed.host.empty()) throw std::invalid_argument("expected host:port, the host is missing");
  const char* begin = address.data() + colon + 1;
  const char* end = address.data() + address.size();
  const auto result = std::from_chars(begin, end, parsed.port);
  if (begin == end || result.ec != std::errc() || result.ptr != end || parsed.port < 0 ||
      parsed.port > 65535) {
    throw std::invalid_argument("the port must be a number between 0 and 65535");
  }
  return parsed;
}

struct MetricsHttpServer::Impl {
  httplib::Server server;
  int port = -1;
  std::thread thread;
  std::atomic<bool> listen_returned{false};

  ~Impl() {
    if (!thread.joinable()) return;
    server.stop();
    thread.join();
  }
};

MetricsHttpServer::MetricsHttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

MetricsHttpServer::~MetricsHttpServer() = default;

int MetricsHttpServer::port() const { return impl_->port; }

std::unique_ptr<MetricsHttpServer> MetricsHttpServer::start(const std::string& address,
                                                            const Metrics& metrics) {
  const auto error = [&address](const std::string& what) {
    return std::runtime_error("metrics address '" + address + "': " + what);
  };
  HostPort host_port;
  try {
    host_port = parseHostPort(address);
  } catch (const std::invalid_argument& e) {
    throw error(e.what());
  }

  auto impl = std::make_unique<Impl>();
  httplib::Server& server = impl->server;
  server.new_task_queue = [] { return new httplib::ThreadPool(kHttpThreads); };
  server.set_socket_options(exclusiveSocketOptions);
  server.Get("/metrics", [&metrics](const httplib::Request&, httplib::Response& response) {
    response.set_content(metrics.renderPrometheus(), kContentType);
  });
  server.Get("/healthz", [](const httplib::Request&, httplib::Response& response) {
    response.set_content("ok", "text/plain");
  });

  if (host_port.port == 0) {
    impl->port = server.bind_to_any_port(host_port.host);
  } else if (server.bind_to_port(host_port.host, host_port.port)) {
    impl->port = host_port.port;
  }
  if (impl->port < 0) {
    throw error(
        "cannot listen (the port is in use, or the host is not an address of this machine)");
  }

  // The socket accepts connections from here on. stop() only takes effect once the server loop
  // runs, so wait for it before anyone can destroy the server.
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] {
    raw->server.listen_after_bind();
    raw->listen_returned = true;
  });
  while (!server.is_running() && !impl->listen_returned) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (impl->listen_returned) throw error("the server stopped as soon as it started");
  return std::unique_ptr<MetricsHttpServer>(new MetricsHttpServer(std::move(impl)));
}

}  // namespace pto::server
