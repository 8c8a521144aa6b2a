// pto-server: the planning service. Flags and environment variables: pto-server --help.
//
// Prints "pto-server listening on HOST:PORT" (and "metrics on HOST:PORT", "web view on URL") on
// standard output once it serves, so that a caller that asked for port 0 learns the port; logs go
// to standard error.
// SIGTERM or SIGINT: stop accepting, let jobs finish within --shutdown-grace, cancel the rest,
// send every stream its final message, exit 0. Exit 2: usage error; 1: it could not start.

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

#include <pthread.h>

#include <google/protobuf/stubs/logging.h>

#include "pto/core/base/log.h"
#include "pto/server/pto_server.h"
#include "pto/server/server_options.h"

namespace {

// protobuf's own messages (e.g. "String field ... contains invalid UTF-8 data" for a request that
// then does not parse) into the server's log, in its format, at warn level and one line each.
void protobufLog(google::protobuf::LogLevel level, const char* /*file*/, int /*line*/,
                 const std::string& message) {
  constexpr std::size_t kMaxLength = 300;
  std::string text = message.substr(0, kMaxLength);
  for (char& c : text) {
    if (c == '\n' || c == '\r' || c == '"') c = ' ';
  }
  const std::string line = "event=protobuf_log message=\"" + text + "\"";
  if (level >= google::protobuf::LOGLEVEL_ERROR) {
    pto::core::log::warn(line);
  } else {
    pto::core::log::debug(line);
  }
}

pto::core::log::Level parseLevel(const std::string& name) {
  using pto::core::log::Level;
  if (name == "trace") return Level::kTrace;
  if (name == "debug") return Level::kDebug;
  if (name == "warn") return Level::kWarn;
  if (name == "error") return Level::kError;
  if (name == "off") return Level::kOff;
  return Level::kInfo;
}

// The host part of a listen address, for the line that tells the port.
std::string hostOf(const std::string& listen) {
  const auto colon = listen.rfind(':');
  return colon == std::string::npos ? listen : listen.substr(0, colon);
}

}  // namespace

int main(int argc, char** argv) {
  const pto::server::ParsedOptions parsed =
      pto::server::parseServerOptions(argc, argv, [](const std::string& name) -> std::optional<std::string> {
        const char* value = std::getenv(name.c_str());
        if (value == nullptr) return std::nullopt;
        return std::string(value);
      });
  if (parsed.exit_code >= 0) {
    (parsed.exit_code == 0 ? std::cout : std::cerr) << parsed.output;
    return parsed.exit_code;
  }
  const pto::server::ServerOptions& options = parsed.options;

  // Signals are taken by one thread with sigwait; every other thread has them blocked.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  pto::core::log::useStderr(options.log_format == "json" ? pto::core::log::Format::kJson
                                                         : pto::core::log::Format::kText);
  pto::core::log::setLevel(parseLevel(options.log_level));
  pto::core::log::routeOmplMessages();
  google::protobuf::SetLogHandler(&protobufLog);

  std::unique_ptr<pto::server::PtoServer> server;
  try {
    server = pto::server::PtoServer::start(options);
  } catch (const std::exception& e) {
    std::cerr << "pto-server: " << e.what() << "\n";
    return 1;
  }
  std::cout << "pto-server listening on " << hostOf(options.listen) << ":" << server->port()
            << std::endl;
  if (server->metricsPort() != 0) {
    std::cout << "metrics on " << hostOf(options.metrics_address) << ":" << server->metricsPort()
              << std::endl;
  }
  if (server->webPort() != 0) {
    std::cout << "web view on " << (options.tls_cert.empty() ? "http" : "https") << "://"
              << hostOf(options.web_address) << ":" << server->webPort() << "/" << std::endl;
  }

  int signal = 0;
  sigwait(&signals, &signal);
  pto::core::log::info(std::string("event=signal name=") + (signal == SIGTERM ? "SIGTERM" : "SIGINT"));
  const auto grace = std::chrono::milliseconds(
      static_cast<long long>(options.shutdown_grace_seconds * 1000.0));
  server->shutdown(grace);
  server.reset();
  return 0;
}
