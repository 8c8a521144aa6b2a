#pragma once

// The `pto` command line: scenes, plans, jobs, health and pictures against pto-server, through
// PtoClient. `pto --help` and docs/cli.md list the commands.
//
// Exit codes: 0 a complete tree (or the command succeeded), 1 a plan that ended without a
// complete tree (incomplete, no solution, timed out, cancelled), 2 a usage error, 3 a server or
// network error (unreachable, unauthenticated, deadline), 4 invalid input (a bad file, a scene or
// option the server rejects: the message names the field).

#include <functional>
#include <iosfwd>
#include <optional>
#include <string>

namespace pto::client {

constexpr int kExitOk = 0;
constexpr int kExitIncomplete = 1;
constexpr int kExitUsage = 2;
constexpr int kExitServer = 3;
constexpr int kExitInvalidInput = 4;

struct CliEnvironment {
  std::function<std::optional<std::string>(const std::string&)> getenv;
  /// Whether standard output is a terminal (live progress line) or not (plain lines).
  bool interactive = false;
};

/// Runs one command; returns its exit code. Never throws.
int runCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
           const CliEnvironment& environment);

}  // namespace pto::client
