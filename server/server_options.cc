#include "pto/server/server_options.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "pto/core/base/errors.h"
#include "pto/server/metrics.h"
#include "pto/server/request_limits.h"

namespace pto::server {
namespace {

constexpr int kMaxWorkers = 256;
constexpr long long kMaxQueued = 1000000;
constexpr double kMaxJobSeconds = 7 * 24 * 3600.0;
constexpr long long kMaxJobMemoryMb = 16LL * 1024 * 1024;  // 16 TiB
constexpr int kMaxMessageMb = 1024;
constexpr long long kMaxJobHistory = 1000000;
constexpr double kMaxShutdownGraceSeconds = 3600.0;
constexpr double kMinLeaseSeconds = 0.5;
constexpr double kMaxLeaseSeconds = 60.0;
constexpr const char* kRunHelp = "\nRun with --help for more information.\n";

// One value and where it came from: "--workers" or "PTO_WORKERS".
struct Source {
  std::string name;
  std::string value;
};

class UsageError : public std::runtime_error {
 public:
  UsageError(const std::string& name, const std::string& what)
      : std::runtime_error(name + ": " + what) {}
  /// A check shared with the services' (request_limits.h), its field being the flag's source.
  explicit UsageError(const core::InvalidInputError& e) : std::runtime_error(e.what()) {}
};

// One flag and its variable: how a value is checked and stored, and what --help says.
struct Setting {
  std::string flag;  ///< without the leading dashes
  std::string type_name;
  std::string description;
  std::function<void(const Source&, ServerOptions&)> apply;
  std::string default_text;  ///< shown by --help; empty shows none
};

std::string envName(const std::string& flag) {
  std::string name = "PTO_";
  for (const char c : flag) {
    name += c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return name;
}

std::string formatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

long long parseInteger(const Source& source, long long min, long long max) {
  const char* begin = source.value.data();
  const char* end = begin + source.value.size();
  long long value = 0;
  const auto result = std::from_chars(begin, end, value);
  const std::string range =
      "must be between " + std::to_string(min) + " and " + std::to_string(max);
  if (result.ec == std::errc::result_out_of_range && result.ptr == end) {
    throw UsageError(source.name, range);
  }
  if (begin == end || result.ec != std::errc() || result.ptr != end) {
    throw UsageError(source.name, "not an integer: '" + source.value + "'");
  }
  if (value < min || value > max) throw UsageError(source.name, range);
  return value;
}

// Seconds in (0, max], or [0, max] with `allow_zero`.
double parseSeconds(const Source& source, bool allow_zero, double max) {
  const char* begin = source.value.data();
  const char* end = begin + source.value.size();
  double value = 0.0;
  const auto result = std::from_chars(begin, end, value);
  if (begin == end || result.ec != std::errc() || result.ptr != end || !std::isfinite(value)) {
    throw UsageError(source.name, "not a number of seconds: '" + source.value + "'");
  }
  if ((allow_zero ? value < 0.0 : value <= 0.0) || value > max) {
    throw UsageError(source.name, std::string(allow_zero ? "must be between 0" : "must be > 0") +
                                      " and at most " + formatNumber(max) + " (seconds)");
  }
  return value;
}

void checkHostPort(const Source& source) {
  try {
    (void)parseHostPort(source.value);
  } catch (const std::invalid_argument& e) {
    throw UsageError(source.name, "'" + source.value + "': " + e.what());
  }
}

void checkListenAddress(const Source& source) {
  if (source.value.empty()) throw UsageError(source.name, "must not be empty");
  for (const std::string prefix : {"unix:", "unix-abstract:"}) {
    if (source.value.rfind(prefix, 0) == 0) {
      if (source.value.size() == prefix.size()) {
        throw UsageError(source.name, "'" + source.value + "': the socket path is missing");
      }
      return;
    }
  }
  checkHostPort(source);
}

template <typename T>
Setting integer(std::string flag, std::string description, T ServerOptions::*field, long long min,
                long long max) {
  const ServerOptions defaults;
  return {std::move(flag), "INT", std::move(description),
          [field, min, max](const Source& source, ServerOptions& options) {
            options.*field = static_cast<T>(parseInteger(source, min, max));
          },
          std::to_string(defaults.*field)};
}

Setting seconds(std::string flag, std::string description, double ServerOptions::*field,
                bool allow_zero, double max) {
  const ServerOptions defaults;
  return {std::move(flag), "SECONDS", std::move(description),
          [field, allow_zero, max](const Source& source, ServerOptions& options) {
            options.*field = parseSeconds(source, allow_zero, max);
          },
          formatNumber(defaults.*field)};
}

Setting boolean(std::string flag, std::string description, bool ServerOptions::*field) {
  const ServerOptions defaults;
  return {std::move(flag), "BOOL", description + ": true|false",
          [field](const Source& source, ServerOptions& options) {
            if (source.value != "true" && source.value != "false") {
              throw UsageError(source.name, "must be true or false, not '" + source.value + "'");
            }
            options.*field = source.value == "true";
          },
          defaults.*field ? "true" : "false"};
}

Setting text(std::string flag, std::string type_name, std::string description,
             std::string ServerOptions::*field,
             std::function<void(const Source&)> check = nullptr) {
  const ServerOptions defaults;
  return {std::move(flag), std::move(type_name), std::move(description),
          [field, check = std::move(check)](const Source& source, ServerOptions& options) {
            if (check) check(source);
            options.*field = source.value;
          },
          defaults.*field};
}

// A file or directory; empty is unset. Checked here for length only: the server opens it.
Setting path(std::string flag, std::string type_name, std::string description,
             std::string ServerOptions::*field) {
  return text(std::move(flag), std::move(type_name), std::move(description), field,
              [](const Source& source) {
                try {
                  checkLength(source.name, source.value, kMaxPathBytes);
                } catch (const core::InvalidInputError& e) {
                  throw UsageError(e);
                }
              });
}

Setting choice(std::string flag, std::string description, std::string ServerOptions::*field,
               std::vector<std::string> choices) {
  std::string listed;
  for (const std::string& c : choices) listed += (listed.empty() ? "" : "|") + c;
  return text(std::move(flag), "TEXT", description + ": " + listed, field,
              [choices = std::move(choices), listed](const Source& source) {
                for (const std::string& c : choices) {
                  if (source.value == c) return;
                }
                throw UsageError(source.name,
                                 "must be one of " + listed + ", not '" + source.value + "'");
              });
}

std::vector<Setting> settings() {
  using O = ServerOptions;
  return {
      text("listen", "ADDRESS", "gRPC address host:port (port 0 picks one) or unix:PATH",
           &O::listen, checkListenAddress),
      path("data-dir", "DIR", "store scenes in this folder (default: in memory only)",
           &O::data_dir),
      text("database-url", "URL",
           "store scenes in PostgreSQL, e.g. postgresql://user@host/pto (default: off)",
           &O::database_url),
      integer("workers", "planning threads (0: one per core)", &O::workers, 0, kMaxWorkers),
      integer("max-queued", "jobs that may wait for a worker", &O::max_queued, 0, kMaxQueued),
      seconds("max-job-time", "planning time limit of a job", &O::max_job_seconds, false,
              kMaxJobSeconds),
      integer("max-job-vertices", "roadmap vertex limit of a job (0: none)", &O::max_job_vertices,
              0, std::numeric_limits<long long>::max()),
      integer("max-job-memory-mb", "memory limit of a job in MiB (0: none)", &O::max_job_memory_mb,
              0, kMaxJobMemoryMb),
      integer("max-message-mb", "largest gRPC message in MiB", &O::max_message_mb, 1,
              kMaxMessageMb),
      path("tls-cert", "FILE", "TLS certificate chain (PEM; needs --tls-key)", &O::tls_cert),
      path("tls-key", "FILE", "TLS private key (PEM; needs --tls-cert)", &O::tls_key),
      path("tls-client-ca", "FILE", "require client certificates signed by this CA (PEM)",
           &O::tls_client_ca),
      path("token-file", "FILE", "require a bearer token from this file (one per line)",
           &O::token_file),
      choice("log-level", "log level", &O::log_level,
             {"trace", "debug", "info", "warn", "error", "off"}),
      choice("log-format", "log format", &O::log_format, {"text", "json"}),
      text("metrics-address", "ADDRESS", "serve Prometheus metrics on host:port (default: off)",
           &O::metrics_address,
           [](const Source& source) {
             if (!source.value.empty()) checkHostPort(source);
           }),
      text("web-address", "ADDRESS", "serve the web view on host:port (default: off)",
           &O::web_address,
           [](const Source& source) {
             if (!source.value.empty()) checkHostPort(source);
           }),
      integer("web-max-connections", "live job pages the web view serves at once",
              &O::web_max_connections, 1, 1024),
      seconds("shutdown-grace", "on SIGTERM, how long running jobs may go on",
              &O::shutdown_grace_seconds, true, kMaxShutdownGraceSeconds),
      choice("reflection",
             "server reflection: open, off or token (default: open; token with --token-file)",
             &O::reflection, {"open", "off", "token"}),
      integer("keep-versions", "versions of each scene id kept (0: all)", &O::keep_versions, 0,
              kMaxJobHistory),
      integer("job-history", "finished jobs kept", &O::job_history, 1, kMaxJobHistory),
      integer("job-history-mb", "memory of the finished jobs' trees kept, MiB (0: no bound)",
              &O::job_history_mb, 0, kMaxJobMemoryMb),
      integer("roadmap-cache-mb",
              "memory of the roadmaps kept for later jobs on the same stored scene version, MiB "
              "(0: no roadmap cache)",
              &O::roadmap_cache_mb, 0, kMaxJobMemoryMb),
      boolean("roadmap-cache-persist",
              "keep the cached roadmaps in files (--roadmap-dir) across restarts",
              &O::roadmap_cache_persist),
      path("roadmap-dir", "DIR",
           "the cached roadmaps' files, one server per folder (default: DATA_DIR/roadmaps with "
           "--data-dir, none without; needs --data-dir or --database-url)",
           &O::roadmap_dir),
      integer("roadmap-cache-disk-mb",
              "disk the persisted roadmaps may take, MiB (0: no bound); oldest written first out",
              &O::roadmap_cache_disk_mb, 0, kMaxJobMemoryMb),
      seconds("lease-seconds",
              "with --database-url: how long a replica's claim on a job holds without a "
              "heartbeat before another replica takes the job over",
              &O::lease_seconds, false, kMaxLeaseSeconds),
  };
}

// Settings that only make sense together. `name` gives where a flag's value came from.
void checkCombinations(const ServerOptions& options,
                       const std::function<std::string(const std::string&)>& name) {
  if (!options.tls_cert.empty() && options.tls_key.empty()) {
    throw UsageError(name("tls-cert"), "requires --tls-key");
  }
  if (!options.tls_key.empty() && options.tls_cert.empty()) {
    throw UsageError(name("tls-key"), "requires --tls-cert");
  }
  if (!options.tls_client_ca.empty() && options.tls_cert.empty()) {
    throw UsageError(name("tls-client-ca"), "requires --tls-cert and --tls-key");
  }
  if (!options.database_url.empty() && !options.data_dir.empty()) {
    throw UsageError(name("database-url"), "cannot be used with --data-dir (one scene store)");
  }
  if (!options.roadmap_dir.empty() && options.data_dir.empty() && options.database_url.empty()) {
    throw UsageError(name("roadmap-dir"),
                     "requires --data-dir or --database-url (scenes kept in memory are gone at "
                     "a restart, and their roadmaps with them)");
  }
  if (options.lease_seconds < kMinLeaseSeconds) {
    throw UsageError(name("lease-seconds"), "must be at least " + formatNumber(kMinLeaseSeconds) +
                                                " (seconds)");
  }
  if (options.reflection == "token" && options.token_file.empty()) {
    throw UsageError(name("reflection"), "'token' requires --token-file");
  }
}

}  // namespace

std::string roadmapDir(const ServerOptions& options) {
  if (!options.roadmap_cache_persist || options.roadmap_cache_mb == 0) return "";
  if (!options.roadmap_dir.empty()) return options.roadmap_dir;
  return options.data_dir.empty() ? "" : options.data_dir + "/roadmaps";
}

ParsedOptions parseServerOptions(
    int argc, const char* const* argv,
    const std::function<std::optional<std::string>(const std::string&)>& getenv) {
  ParsedOptions parsed;
  const std::vector<Setting> all = settings();
  std::vector<std::string> values(all.size());

  CLI::App app{"pto-server: the pto.v1 SceneService and PlannerService over gRPC", "pto-server"};
  app.footer(
      "Every flag --some-name can also be set by the variable PTO_SOME_NAME; the flag wins.");
  for (std::size_t i = 0; i < all.size(); ++i) {
    CLI::Option* option = app.add_option(
        "--" + all[i].flag, values[i], all[i].description + " [env " + envName(all[i].flag) + "]");
    option->type_name(all[i].type_name);
    if (!all[i].default_text.empty()) option->default_str(all[i].default_text);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    parsed.exit_code = 0;
    parsed.output = app.help();
    return parsed;
  } catch (const CLI::ParseError& e) {
    parsed.exit_code = 2;
    parsed.output = e.what() + std::string(kRunHelp);
    return parsed;
  }

  std::map<std::string, std::string> source_names;  // flag -> "--flag" or "PTO_FLAG"
  try {
    for (std::size_t i = 0; i < all.size(); ++i) {
      const std::string flag = "--" + all[i].flag;
      Source source;
      if (app.count(flag) > 0) {
        source = {flag, values[i]};
      } else if (auto value = getenv(envName(all[i].flag)); value && !value->empty()) {
        source = {envName(all[i].flag), *value};
      } else {
        continue;
      }
      all[i].apply(source, parsed.options);
      source_names[all[i].flag] = source.name;
    }
    checkCombinations(parsed.options, [&source_names](const std::string& flag) {
      const auto found = source_names.find(flag);
      return found != source_names.end() ? found->second : "--" + flag;
    });
  } catch (const UsageError& e) {
    parsed.exit_code = 2;
    parsed.output = e.what() + std::string(kRunHelp);
  }
  return parsed;
}

}  // namespace pto::server
