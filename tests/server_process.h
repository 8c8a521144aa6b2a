#pragma once

// Helpers for tests that run the project's binaries as processes: pto-server in the background,
// a command run to completion with its output, a plain HTTP GET, a file's text.

#include <sys/types.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace pto::testing {

/// pto-server (PTO_SERVER_BINARY) as a child process. Its standard output is read for the
/// "listening on" line; its standard error is appended to `log_path`. Killed when destroyed.
class ServerProcess {
 public:
  ServerProcess(const std::vector<std::string>& flags, const std::string& log_path);
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  /// The port from "pto-server listening on HOST:PORT", or 0 if the process ended first.
  int readPort();
  /// The port from the next "metrics on HOST:PORT" line, or 0.
  int readMetricsPort();
  /// The port from the next "web view on SCHEME://HOST:PORT/" line, or 0.
  int readWebPort();
  /// Sends `signal` and waits (at most `timeout`) for the exit; the exit status, or -1.
  int stop(int signal, std::chrono::milliseconds timeout);
  /// Waits for the process to end by itself; its exit status.
  int wait();
  [[nodiscard]] pid_t pid() const { return pid_; }

 private:
  /// The port at the end of the next line if it starts with `marker` (before a final '/'), or 0.
  int nextLinePort(const std::string& marker);

  pid_t pid_ = -1;
  bool reaped_ = false;
  FILE* out_ = nullptr;
};

struct CommandResult {
  int exit_code = -1;  ///< 128 + signal when killed
  std::string out;
  std::string err;
};

/// Runs `argv` (argv[0] a path) to completion, with `env` ("NAME=value") added to the
/// environment and standard input from /dev/null; kills it after `timeout`.
CommandResult runCommand(const std::vector<std::string>& argv,
                         const std::vector<std::string>& env = {},
                         std::chrono::milliseconds timeout = std::chrono::milliseconds(60000));

/// GET http://127.0.0.1:port/path over a plain socket; the whole response, headers included.
std::string httpGet(int port, const std::string& path);

std::string readFile(const std::string& path);

}  // namespace pto::testing
