#pragma once

// One libpq connection for the PostgreSQL job store (postgres_job_store.h): statements with text
// or bytea parameters, transactions, LISTEN/NOTIFY, and a reset when the connection broke (the
// database restarted): a call on a broken connection resets it first, so after a restart one
// call fails and the next reconnects. Not thread safe: one thread at a time (each store thread
// has its own; the RPC handlers share one under a mutex).

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

struct pg_conn;
struct pg_result;

namespace pto::server {

/// The connection's last error message, without libpq's trailing newline.
[[nodiscard]] std::string postgresMessage(const pg_conn* connection);

/// A statement's result rows (owned; freed with the object).
class PgRows {
 public:
  explicit PgRows(pg_result* result);
  [[nodiscard]] int size() const;
  [[nodiscard]] bool null(int row, int column) const;
  [[nodiscard]] std::string text(int row, int column) const;
  [[nodiscard]] long long integer(int row, int column) const;
  [[nodiscard]] bool boolean(int row, int column) const;
  /// A bytea column (the statement's result is text; this unescapes it).
  [[nodiscard]] std::string bytes(int row, int column) const;
  /// Rows an UPDATE/DELETE touched.
  [[nodiscard]] long long affected() const;

 private:
  friend class PostgresConnection;
  std::shared_ptr<pg_result> result_;
};

/// A statement parameter: text, bytea (binary) or SQL NULL.
struct PgParam {
  std::optional<std::string> value;
  bool binary = false;
  static PgParam text(std::string v) { return {std::move(v), false}; }
  static PgParam bytes(std::string v) { return {std::move(v), true}; }
  static PgParam null() { return {std::nullopt, false}; }
};

class PostgresConnection {
 public:
  /// Connects; throws std::runtime_error("cannot connect: ...") when it cannot.
  explicit PostgresConnection(const std::string& url);
  ~PostgresConnection();
  PostgresConnection(const PostgresConnection&) = delete;
  PostgresConnection& operator=(const PostgresConnection&) = delete;

  /// Runs `sql`; the rows, or nullopt with error() set (the server's message).
  std::optional<PgRows> run(const std::string& sql, const std::vector<PgParam>& params = {});
  /// BEGIN, `body`, COMMIT; `body` returns false to roll back. False on any failure.
  bool transaction(const std::function<bool()>& body);
  [[nodiscard]] const std::string& error() const { return error_; }

  /// LISTEN on `channels` (again after every reset).
  void listen(std::vector<std::string> channels);
  /// Waits up to `timeout_ms` for notifications; each as (channel, payload).
  std::vector<std::pair<std::string, std::string>> notifications(int timeout_ms);

 private:
  /// Resets a broken connection; true when it is usable.
  bool ensureConnected();
  /// The server closed this idle connection (it restarted), as far as the socket shows.
  bool peerClosed();

  pg_conn* connection_ = nullptr;
  std::vector<std::string> channels_;
  std::string error_;
};

}  // namespace pto::server
