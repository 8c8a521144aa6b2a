#include "pto/server/postgres_connection.h"

#include <libpq-fe.h>
#include <poll.h>

#include <cstdlib>
#include <stdexcept>

namespace pto::server {

std::string postgresMessage(const pg_conn* connection) {
  std::string message = PQerrorMessage(connection);
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) {
    message.pop_back();
  }
  return message;
}

PgRows::PgRows(pg_result* result) : result_(result, &PQclear) {}

int PgRows::size() const { return PQntuples(result_.get()); }

bool PgRows::null(int row, int column) const {
  return PQgetisnull(result_.get(), row, column) != 0;
}

std::string PgRows::text(int row, int column) const {
  return PQgetvalue(result_.get(), row, column);
}

long long PgRows::integer(int row, int column) const {
  return std::strtoll(PQgetvalue(result_.get(), row, column), nullptr, 10);
}

bool PgRows::boolean(int row, int column) const {
  return PQgetvalue(result_.get(), row, column)[0] == 't';
}

std::string PgRows::bytes(int row, int column) const {
  std::size_t length = 0;
  unsigned char* raw = PQunescapeBytea(
      reinterpret_cast<const unsigned char*>(PQgetvalue(result_.get(), row, column)), &length);
  if (raw == nullptr) return {};
  std::string out(reinterpret_cast<const char*>(raw), length);
  PQfreemem(raw);
  return out;
}

long long PgRows::affected() const { return std::atoll(PQcmdTuples(result_.get())); }

PostgresConnection::PostgresConnection(const std::string& url)
    : connection_(PQconnectdb(url.c_str())) {
  if (PQstatus(connection_) != CONNECTION_OK) {
    const std::string message = postgresMessage(connection_);
    PQfinish(connection_);
    throw std::runtime_error("cannot connect: " + message);
  }
}

PostgresConnection::~PostgresConnection() { PQfinish(connection_); }

bool PostgresConnection::peerClosed() {
  // Reads while the idle socket has something: a notice, then the end of the stream.
  for (int round = 0; round < 8; ++round) {
    pollfd fd{PQsocket(connection_), POLLIN, 0};
    if (::poll(&fd, 1, 0) <= 0) return false;
    if (PQconsumeInput(connection_) == 0 || PQstatus(connection_) != CONNECTION_OK) return true;
  }
  return false;
}

bool PostgresConnection::ensureConnected() {
  // A server that went away has usually said so (a FATAL notice, then EOF): reading what is
  // pending finds that, so the statement goes to a fresh connection instead of failing.
  if (PQstatus(connection_) == CONNECTION_OK && !peerClosed()) return true;
  PQreset(connection_);
  if (PQstatus(connection_) != CONNECTION_OK) {
    error_ = postgresMessage(connection_);
    return false;
  }
  for (const std::string& channel : channels_) {
    PQclear(PQexec(connection_, ("LISTEN " + channel).c_str()));
  }
  return true;
}

std::optional<PgRows> PostgresConnection::run(const std::string& sql,
                                              const std::vector<PgParam>& params) {
  if (!ensureConnected()) return std::nullopt;
  std::vector<const char*> values;
  std::vector<int> lengths;
  std::vector<int> formats;
  for (const PgParam& p : params) {
    values.push_back(p.value ? p.value->data() : nullptr);
    lengths.push_back(p.value ? static_cast<int>(p.value->size()) : 0);
    formats.push_back(p.binary ? 1 : 0);
  }
  PgRows rows(PQexecParams(connection_, sql.c_str(), static_cast<int>(params.size()), nullptr,
                           values.data(), lengths.data(), formats.data(), 0));
  const ExecStatusType status = PQresultStatus(rows.result_.get());
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
    error_ = postgresMessage(connection_);
    if (error_.empty()) error_ = "the database call failed";
    return std::nullopt;
  }
  return rows;
}

bool PostgresConnection::transaction(const std::function<bool()>& body) {
  if (!run("BEGIN")) return false;
  if (!body()) {
    const std::string why = error_;
    (void)run("ROLLBACK");
    error_ = why;
    return false;
  }
  return run("COMMIT").has_value();
}

void PostgresConnection::listen(std::vector<std::string> channels) {
  channels_ = std::move(channels);
  for (const std::string& channel : channels_) (void)run("LISTEN " + channel);
}

std::vector<std::pair<std::string, std::string>> PostgresConnection::notifications(
    int timeout_ms) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!ensureConnected()) {
    ::poll(nullptr, 0, timeout_ms);  // the database is away: wait before the next try
    return out;
  }
  const auto drain = [&] {
    while (PGnotify* n = PQnotifies(connection_)) {
      out.emplace_back(n->relname, n->extra);
      PQfreemem(n);
    }
  };
  drain();  // read already, by a statement or a check of the socket on this connection
  if (!out.empty()) return out;
  pollfd fd{PQsocket(connection_), POLLIN, 0};
  if (::poll(&fd, 1, timeout_ms) > 0) {
    // A dead server shows here as a failed read: the status turns bad and the next call resets.
    if (PQconsumeInput(connection_) == 0) return out;
  }
  drain();
  return out;
}

}  // namespace pto::server
