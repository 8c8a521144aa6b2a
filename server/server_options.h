#pragma once

// The pto-server configuration, from command-line flags and environment variables.
//
// Every flag --some-name has the variable PTO_SOME_NAME; a flag wins over its variable, and an
// empty variable counts as unset. Values are validated here, ranges and combinations, with
// messages that name the flag or variable the value came from ("--workers: must be between 0
// and 256", "PTO_WORKERS: not an integer: 'abc'"). Files (TLS, tokens) are only named here; the
// server reads them at startup.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace pto::server {

struct ServerOptions {
  /// gRPC address: "host:port" ("[::1]:50051" for IPv6; port 0 picks a free port, which the
  /// server prints), or a "unix:" / "unix-abstract:" socket. --listen, PTO_LISTEN.
  std::string listen = "0.0.0.0:50051";
  /// PostgreSQL connection (libpq URI or key=value string) of a scene store that replicas share;
  /// never logged (it may hold a password). Exclusive with data_dir. --database-url,
  /// PTO_DATABASE_URL.
  std::string database_url;
  /// Where scenes are stored; empty keeps them in memory only. --data-dir, PTO_DATA_DIR.
  std::string data_dir;
  /// Planning threads, 0..256; 0 is std::thread::hardware_concurrency(). --workers.
  int workers = 0;
  /// Jobs that may wait for a worker before submissions are refused. --max-queued.
  std::size_t max_queued = 64;
  /// Planning time limit of one job, seconds, > 0. --max-job-time.
  double max_job_seconds = 300;
  /// Roadmap vertex limit of one job; 0 for none. --max-job-vertices.
  std::uint64_t max_job_vertices = 0;
  /// Memory limit of one job, MiB; 0 for none. --max-job-memory-mb.
  std::uint64_t max_job_memory_mb = 0;
  /// Largest gRPC message, received or sent, MiB, 1..1024. --max-message-mb.
  int max_message_mb = 64;
  /// PEM files. Certificate and key go together; a client CA (which makes the server require
  /// and verify client certificates) needs both. --tls-cert, --tls-key, --tls-client-ca.
  std::string tls_cert, tls_key, tls_client_ca;
  /// Bearer tokens, one per line (see bearer_auth.h); empty: no authentication. --token-file.
  std::string token_file;
  std::string log_level = "info";   ///< trace|debug|info|warn|error|off. --log-level.
  std::string log_format = "text";  ///< text|json. --log-format.
  /// Prometheus endpoint "host:port", e.g. 127.0.0.1:9090; empty: off. --metrics-address.
  std::string metrics_address;
  /// The web view (server/web/web_view.h) "host:port", e.g. 127.0.0.1:8080; empty: off. Its own
  /// listener, HTTPS with --tls-cert, the bearer tokens of --token-file. --web-address.
  std::string web_address;
  /// Live job pages (event streams) the web view serves at once, 1..1024. --web-max-connections.
  int web_max_connections = 32;
  /// On SIGTERM/SIGINT, how long running jobs may go on before they are cancelled, seconds.
  /// --shutdown-grace.
  double shutdown_grace_seconds = 10;
  /// Server reflection: "open" (anyone may read the schema), "off", "token" (callers with a
  /// bearer token only; needs --token-file), or empty: open without --token-file, token with it.
  /// --reflection.
  std::string reflection;
  /// Versions of each scene id the registry keeps (0: every version); older ones are dropped on
  /// the id's next PutScene unless a queued or running job uses them. --keep-versions.
  std::int64_t keep_versions = 100;
  /// Finished jobs kept for GetJob/WatchJob/ListJobs, by count. --job-history.
  std::size_t job_history = 1000;
  /// Memory of the best trees the job history keeps, MiB (0: no bound); past it the oldest
  /// finished jobs' trees are dropped first. --job-history-mb.
  std::size_t job_history_mb = 256;
  /// Memory of the roadmaps kept for later jobs on the same stored scene version, MiB (0: no
  /// roadmap cache). --roadmap-cache-mb.
  std::size_t roadmap_cache_mb = 512;
  /// The roadmap cache's entries are written to roadmapDir(*this) and a restarted server loads
  /// them (RoadmapStore); false: no files are read or written. --roadmap-cache-persist
  /// (true|false).
  bool roadmap_cache_persist = true;
  /// Where those files are kept, a directory created if missing; empty: data_dir/roadmaps with
  /// data_dir, none without. With database_url it gives a replica a local directory of its own:
  /// one server per directory (a second one using it is refused at start). Needs data_dir or
  /// database_url (scenes in memory are gone at a restart, and their files with them).
  /// --roadmap-dir.
  std::string roadmap_dir;
  /// Disk those files may take, MiB (0: no bound); past it the oldest written go.
  /// --roadmap-cache-disk-mb.
  std::size_t roadmap_cache_disk_mb = 2048;
  /// With database_url: how long a replica's claim on a job holds without a heartbeat (renewed
  /// every third of it), seconds, 0.5..60; after it another replica runs the job again.
  /// --lease-seconds.
  double lease_seconds = 3;
};

/// What parseServerOptions found. exit_code >= 0 means: print `output` and exit with that code
/// (0 after --help, `output` being the usage text; 2 on a usage error, `output` being the
/// message). exit_code -1: run with `options`.
struct ParsedOptions {
  ServerOptions options;
  int exit_code = -1;
  std::string output;
};

/// Every path flag (--data-dir, --roadmap-dir, the TLS and token files): at most this many bytes
/// (Linux's PATH_MAX).
inline constexpr std::size_t kMaxPathBytes = 4096;

/// The directory the roadmap cache's files go to: roadmap_dir, else data_dir + "/roadmaps" with
/// data_dir; empty when nothing is persisted (neither is set, roadmap_cache_persist is false, or
/// there is no roadmap cache: roadmap_cache_mb 0).
[[nodiscard]] std::string roadmapDir(const ServerOptions& options);

/// `getenv` returns a variable's value or nullopt (tests pass a map; main wraps std::getenv).
[[nodiscard]] ParsedOptions parseServerOptions(
    int argc, const char* const* argv,
    const std::function<std::optional<std::string>(const std::string&)>& getenv);

}  // namespace pto::server
