#pragma once

// How a client reaches pto-server: address, transport security, token, deadlines and retries.

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

namespace pto::client {

struct ConnectionOptions {
  /// "host:port"; the CLI takes it from --server or PTO_SERVER.
  std::string target = "localhost:50051";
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
/// read.
[[nodiscard]] std::shared_ptr<grpc::Channel> makeChannel(const ConnectionOptions& options);

}  // namespace pto::client
