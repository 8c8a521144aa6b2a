#pragma once

// The web view of pto-server (--web-address): a page listing stored scenes and jobs, a live page
// per job (the scene top-down and the best path tree as it improves), and the JSON endpoints and
// Server-Sent Events under them (web_api.h, job_event_stream.h), over HTTP, or HTTPS when the
// server has TLS. docs/service.md, "Web view".
//
// Security: with bearer tokens every endpoint under /api/ needs "Authorization: Bearer <token>"
// (checked by the gRPC services' BearerTokenAuthenticator); the page's HTML, CSS and script are
// public — they hold no data and ask for the token (kept in the tab's sessionStorage) before they
// show anything. The page reads the event stream with fetch() (not EventSource, which cannot
// send headers), so the token never appears in a URL.
//
// Bounds: at most `max_live_connections` event streams at once (more are refused with 503 and
// counted); each has its own thread, which is the only one that ever waits for its browser. The
// live and refused streams are in /metrics (pto_web_live_connections,
// pto_web_connections_refused_total).
//
// Not copyable or movable. Stopping (the destructor) ends every stream within about 250 ms.

#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "pto/server/web/web_api.h"

namespace pto::server {

class BearerTokenAuthenticator;
class Metrics;

class WebView {
 public:
  struct Options {
    std::string address;  ///< "host:port"; port 0 picks a free one (see port())
    /// PEM files; with a certificate the view is HTTPS only (and with a client CA it requires
    /// client certificates, like the gRPC port).
    std::string tls_cert, tls_key, tls_client_ca;
    const BearerTokenAuthenticator* auth = nullptr;  ///< optional; must outlive the view
    int max_live_connections = 32;                   ///< event streams at once, >= 1
    std::chrono::milliseconds progress_interval{250};  ///< per stream, as for gRPC streams
    WebApi::Options api;
  };

  /// Listens and serves on its own threads. Throws std::runtime_error naming the address or file
  /// at fault (malformed, cannot bind, unreadable TLS files).
  [[nodiscard]] static std::unique_ptr<WebView> start(const Options& options, JobManager& jobs,
                                                      const SceneRegistry& registry,
                                                      Metrics& metrics);
  ~WebView();
  WebView(const WebView&) = delete;
  WebView& operator=(const WebView&) = delete;

  [[nodiscard]] int port() const;
  /// Event streams open now.
  [[nodiscard]] int liveConnections() const;

 private:
  struct Impl;
  explicit WebView(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pto::server
