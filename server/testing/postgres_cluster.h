#pragma once

// A throwaway PostgreSQL cluster for tests (test support, not shipped): initdb in a temporary
// directory, a server on a free loopback port, a database "pto"; stopped and deleted by the
// destructor. As root the cluster runs as the `postgres` user that Debian's postgresql-15
// package creates (initdb refuses root); otherwise as the current user.

#include <string>

namespace pto::server::testing {

class PostgresCluster {
 public:
  /// Starts the cluster; available() says whether it did (the binaries may be missing), and
  /// error() why not.
  PostgresCluster();
  ~PostgresCluster();
  PostgresCluster(const PostgresCluster&) = delete;
  PostgresCluster& operator=(const PostgresCluster&) = delete;

  [[nodiscard]] bool available() const { return !url_.empty(); }
  [[nodiscard]] const std::string& error() const { return error_; }
  /// postgresql://postgres@127.0.0.1:PORT/pto (as root) or the current user's.
  [[nodiscard]] const std::string& url() const { return url_; }
  /// A fresh, empty database on the cluster (a URL), for a test that needs its own.
  [[nodiscard]] std::string freshDatabase(const std::string& name) const;
  /// Stops the server at once (pg_ctl -m immediate: as a crash) and starts it again on the same
  /// port and data; true when it is back.
  bool restart();

 private:
  /// postgresql://postgres@127.0.0.1:PORT/NAME on this cluster.
  [[nodiscard]] std::string databaseUrl(const std::string& name) const;
  /// Runs a cluster command (as `postgres` when root); true on exit status 0.
  bool run(const std::string& command) const;
  /// pg_ctl start on the cluster's port; true when it accepts connections.
  bool startServer();

  std::string dir_;
  std::string bin_;
  std::string user_;
  int port_ = 0;
  std::string url_;
  std::string error_;
};

}  // namespace pto::server::testing
