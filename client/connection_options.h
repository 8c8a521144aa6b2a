#pragma once

// How a client reaches pto-server: address, transport security, token, deadlines and retries.

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

namespace pto::client {

struct ConnectionOptions {
  /// "host:port", or any gRPC target ("dns:///pto-server-replicas:50051",
  /// "ipv4:10.0.0.1:50051,10.0.0.2:50051"); the CLI takes it from --server or PTO_SERVER.
  std::string target = "localhost:50051";
  /// How calls spread over the addresses the target resolves to: "pick_first" (gRPC's default:
  /// one connection, to the first address that answers) or "round_robin" (a connection to every
  /// address, calls spread over them in turn). Replicas sharing one database (pto-server
  /// --database-url) answer any call, so "round_robin" over a headless Service's DNS name
  /// (`dns:///...`) balances calls; a plain Service's one virtual IP would pin every call of a
  /// channel to one pod. Empty: pick_first. The CLI: --load-balancing or PTO_LOAD_BALANCING.
  std::string load_balancing;
  /// TLS: off unless set. `ca_file` is the PEM of the CA that signed the server's certificate
  /// (empty: the system's roots); a client certificate and key make it mutual TLS.
  bool tls = false;
  std::string ca_file;
  std::string cert_file;
  std::string key_file;
  /// Sent as "authorization: Bearer <token>" on every call when not empty.
  std::string token;
  /// The deadline of a call that does not set its own: unary calls, and the wait for a stream's
  /// first message is not bounded by it (a Plan call's deadline is its time budget plus this).
  std::chrono::milliseconds default_timeout{30000};
  /// Idempotent calls (reads, deletes, cancels, health) failing with UNAVAILABLE are retried up
  /// to this many times, with exponential backoff starting at `initial_backoff` and doubling,
  /// never past the call's deadline.
  int max_retries = 3;
  std::chrono::milliseconds initial_backoff{100};
  /// Largest message received, MiB (path trees of big roadmaps can be large).
  int max_message_mb = 64;
};

/// A channel for `options`. Throws std::runtime_error naming the file when a TLS file cannot be
/// read, or naming load_balancing when it is not one of the policies above.
[[nodiscard]] std::shared_ptr<grpc::Channel> makeChannel(const ConnectionOptions& options);

}  // namespace pto::client
