#include "pto/server/web/web_view.h"

#include <sys/socket.h>

#include <stdexcept>
#include <thread>

#include <httplib.h>

#include "pto/core/base/log.h"
#include "pto/server/bearer_auth.h"
#include "pto/server/metrics.h"
#include "pto/server/web/job_event_stream.h"
#include "pto/server/web/web_assets.h"

namespace pto::server {
namespace {

constexpr const char* kJson = "application/json; charset=utf-8";
// Requests other than event streams are short: a few threads beside one per stream.
constexpr int kShortRequestThreads = 4;
// How often a stream's thread looks up from waiting (to notice a stopping server).
constexpr std::chrono::milliseconds kStreamPoll{250};

// As the metrics listener: SO_REUSEADDR without SO_REUSEPORT, so a second server cannot share
// the port silently.
void exclusiveSocket(int socket) {
  int yes = 1;
  ::setsockopt(socket, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
}

void securityHeaders(httplib::Response& res) {
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("Content-Security-Policy",
                 "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'");
}

void sendError(httplib::Response& res, const WebError& error) {
  res.status = error.httpStatus();
  res.set_content(error.json(), kJson);
}

}  // namespace

struct WebView::Impl {
  Options options;
  JobManager& jobs;
  Metrics& metrics;
  WebApi api;
  std::unique_ptr<httplib::Server> server;
  int port = -1;
  std::thread thread;
  std::atomic<bool> listen_returned{false};
  std::atomic<bool> stopping{false};
  std::atomic<int> live{0};
  SharedImprovementEvents improvements;

  Impl(const Options& o, JobManager& j, const SceneRegistry& registry, Metrics& m)
      : options(o), jobs(j), metrics(m), api(j, registry, o.api) {}

  ~Impl() {
    stopping = true;
    if (!thread.joinable()) return;
    server->stop();
    thread.join();
  }

  void authorize(const httplib::Request& req) const {
    if (options.auth == nullptr) return;
    std::multimap<grpc::string_ref, grpc::string_ref> metadata;
    const std::string header = req.get_header_value("Authorization");
    if (req.has_header("Authorization")) metadata.emplace("authorization", header);
    const grpc::Status status = options.auth->check(metadata);
    if (!status.ok()) throw WebError(401, "UNAUTHENTICATED", status.error_message());
  }

  /// Runs an endpoint: the token first, then `handler` (returning a WebReply); errors as JSON.
  template <typename Handler>
  void json(const httplib::Request& req, httplib::Response& res, Handler&& handler) {
    securityHeaders(res);
    try {
      authorize(req);
      const WebReply reply = handler();
      res.status = reply.status;
      res.set_content(reply.body, kJson);
    } catch (const WebError& e) {
      sendError(res, e);
    } catch (const std::exception& e) {
      sendError(res, WebError(500, "INTERNAL", e.what()));
    }
  }

  void page(httplib::Response& res, const char* name) {
    securityHeaders(res);
    const WebAsset* asset = findWebAsset(name);
    if (asset == nullptr) {
      res.status = 404;
      return;
    }
    res.set_content(std::string(asset->body), std::string(asset->content_type));
  }

  void events(const httplib::Request& req, httplib::Response& res);
  void routes();
};

void WebView::Impl::events(const httplib::Request& req, httplib::Response& res) {
  securityHeaders(res);
  std::shared_ptr<Job> job;
  try {
    authorize(req);
    job = api.findJob(req.matches[1]);
  } catch (const WebError& e) {
    sendError(res, e);
    return;
  }
  if (live.fetch_add(1) >= options.max_live_connections) {
    live.fetch_sub(1);
    metrics.webConnectionRefused();
    sendError(res, WebError(503, "RESOURCE_EXHAUSTED",
                            "too many live connections (limit " +
                                std::to_string(options.max_live_connections) + "); retry later"));
    return;
  }
  metrics.webConnectionOpened();
  JobEventStream::Options stream_options;
  stream_options.progress_interval = options.progress_interval;
  stream_options.shared = &improvements;
  auto stream = std::make_shared<JobEventStream>(std::move(job), stream_options);
  res.set_header("X-Accel-Buffering", "no");
  res.set_chunked_content_provider(
      "text/event-stream",
      [this, stream](std::size_t, httplib::DataSink& sink) {
        if (stopping) {
          sink.done();
          return true;
        }
        const std::string chunk = stream->next(kStreamPoll);
        if (!chunk.empty() && !sink.write(chunk.data(), chunk.size())) return false;
        if (stream->finished()) sink.done();
        return true;
      },
      [this](bool) {
        live.fetch_sub(1);
        metrics.webConnectionClosed();
      });
}

void WebView::Impl::routes() {
  httplib::Server& s = *server;
  s.Get("/", [this](const httplib::Request&, httplib::Response& res) { page(res, "index.html"); });
  s.Get(R"(/jobs/([^/]+))",
        [this](const httplib::Request&, httplib::Response& res) { page(res, "job.html"); });
  s.Get(R"(/assets/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    page(res, req.matches[1].str().c_str());
  });
  s.Get("/api/scenes", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.scenes(req.params); });
  });
  s.Get(R"(/api/scenes/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.scene(req.matches[1], req.params); });
  });
  s.Get("/api/jobs", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.jobs(req.params); });
  });
  s.Post("/api/jobs", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.submit(req.body); });
  });
  s.Get(R"(/api/jobs/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.job(req.matches[1]); });
  });
  s.Get(R"(/api/jobs/([^/]+)/tree)", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.jobTree(req.matches[1]); });
  });
  s.Get(R"(/api/jobs/([^/]+)/scene)", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.jobScene(req.matches[1]); });
  });
  s.Get(R"(/api/jobs/([^/]+)/arm)", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.jobArm(req.matches[1]); });
  });
  s.Post(R"(/api/jobs/([^/]+)/cancel)", [this](const httplib::Request& req, httplib::Response& res) {
    json(req, res, [&] { return api.cancel(req.matches[1]); });
  });
  s.Get(R"(/api/jobs/([^/]+)/events)",
        [this](const httplib::Request& req, httplib::Response& res) { events(req, res); });
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413) {
      sendError(res, WebError(413, "INVALID_ARGUMENT",
                              "body: larger than " + std::to_string(kMaxWebBodyBytes) + " bytes"));
    } else if (res.status == 404) {
      sendError(res, WebError(404, "NOT_FOUND", "path: no such page or endpoint '" +
                                                    req.path.substr(0, 128) + "'"));
    } else if (res.status == 414) {
      sendError(res, WebError(414, "INVALID_ARGUMENT",
                              "request: the request line is longer than 8192 bytes"));
    } else if (res.status == 400) {
      sendError(res, WebError(400, "INVALID_ARGUMENT",
                              "request: malformed HTTP (a header longer than 8192 bytes?)"));
    }
  });
}

WebView::WebView(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

WebView::~WebView() = default;

int WebView::port() const { return impl_->port; }

int WebView::liveConnections() const { return impl_->live.load(); }

std::unique_ptr<WebView> WebView::start(const Options& options, JobManager& jobs,
                                        const SceneRegistry& registry, Metrics& metrics) {
  const auto error = [&options](const std::string& what) {
    return std::runtime_error("web address '" + options.address + "': " + what);
  };
  HostPort host_port;
  try {
    host_port = parseHostPort(options.address);
  } catch (const std::invalid_argument& e) {
    throw error(e.what());
  }
  if (options.max_live_connections < 1) throw error("max_live_connections must be at least 1");

  auto impl = std::make_unique<Impl>(options, jobs, registry, metrics);
  if (options.tls_cert.empty()) {
    impl->server = std::make_unique<httplib::Server>();
  } else {
    impl->server = std::make_unique<httplib::SSLServer>(
        options.tls_cert.c_str(), options.tls_key.c_str(),
        options.tls_client_ca.empty() ? nullptr : options.tls_client_ca.c_str());
    if (!impl->server->is_valid()) {
      throw std::runtime_error("--tls-cert: the web view cannot load the certificate '" +
                               options.tls_cert + "' with the key '" + options.tls_key + "'");
    }
  }
  httplib::Server& server = *impl->server;
  const auto threads = static_cast<std::size_t>(options.max_live_connections + kShortRequestThreads);
  server.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server.set_socket_options(exclusiveSocket);
  server.set_payload_max_length(kMaxWebBodyBytes);
  impl->routes();

  if (host_port.port == 0) {
    impl->port = server.bind_to_any_port(host_port.host);
  } else if (server.bind_to_port(host_port.host, host_port.port)) {
    impl->port = host_port.port;
  }
  if (impl->port < 0) {
    throw error("cannot listen (the port is in use, or the host is not an address of this machine)");
  }
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] {
    raw->server->listen_after_bind();
    raw->listen_returned = true;
  });
  while (!server.is_running() && !impl->listen_returned) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (impl->listen_returned) throw error("the server stopped as soon as it started");
  core::log::info("event=web_view_started port=" + std::to_string(impl->port) +
                  " tls=" + (options.tls_cert.empty() ? "off" : "on") +
                  " auth=" + (options.auth ? "bearer" : "off"));
  return std::unique_ptr<WebView>(new WebView(std::move(impl)));
}

}  // namespace pto::server
