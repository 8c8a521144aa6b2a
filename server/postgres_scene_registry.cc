#include "pto/server/postgres_scene_registry.h"

#include "pto/server/postgres_connection.h"

#include <libpq-fe.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <utility>
#include <vector>

namespace pto::server {
namespace {

// Any constant: the key of the advisory lock that serialises schema creation across replicas.
constexpr long long kSchemaLockKey = 0x70746f5363656e65;  // "ptoScene"

constexpr const char* kCreateSchema = R"sql(
CREATE TABLE IF NOT EXISTS pto_scene_ids (
  id text COLLATE "C" PRIMARY KEY,
  last_version bigint NOT NULL,
  live boolean NOT NULL);
CREATE TABLE IF NOT EXISTS pto_scenes (
  id text COLLATE "C" NOT NULL,
  version bigint NOT NULL,
  digest text NOT NULL,
  created_us bigint NOT NULL,
  scene bytea NOT NULL,
  PRIMARY KEY (id, version));
CREATE SEQUENCE IF NOT EXISTS pto_job_seq;
CREATE TABLE IF NOT EXISTS pto_jobs (
  seq bigint PRIMARY KEY,
  id text COLLATE "C" NOT NULL UNIQUE,
  request_id text COLLATE "C" UNIQUE,
  state text NOT NULL,
  label text NOT NULL,
  scene_id text COLLATE "C" NOT NULL,
  request bytea NOT NULL,
  deadline_us bigint,
  owner text,
  lease_until timestamptz,
  attempt integer NOT NULL DEFAULT 0,
  cancel_requested boolean NOT NULL DEFAULT false,
  improvements bigint NOT NULL DEFAULT 0,
  sequence bigint NOT NULL DEFAULT 0,
  finishes integer NOT NULL DEFAULT 0,
  job bytea NOT NULL);
CREATE INDEX IF NOT EXISTS pto_jobs_open ON pto_jobs (seq) WHERE state IN ('queued', 'running');
)sql";

RegistryError storageError(const std::string& message) {
  return RegistryError{RegistryErrorCode::kStorage, "database_url", message};
}

std::int64_t int64At(const PGresult* result, int row, int column) {
  return std::strtoll(PQgetvalue(result, row, column), nullptr, 10);
}

std::string bytesAt(const PGresult* result, int row, int column) {
  std::size_t length = 0;
  unsigned char* bytes = PQunescapeBytea(
      reinterpret_cast<const unsigned char*>(PQgetvalue(result, row, column)), &length);
  if (bytes == nullptr) return {};
  std::string out(reinterpret_cast<const char*>(bytes), length);
  PQfreemem(bytes);
  return out;
}

std::int64_t nowMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

SceneRecord recordAt(const PGresult* result, int row) {
  // Columns: id, version, digest, created_us.
  SceneRecord record;
  record.id = PQgetvalue(result, row, 0);
  record.version = int64At(result, row, 1);
  record.digest = PQgetvalue(result, row, 2);
  record.created = std::chrono::system_clock::time_point(
      std::chrono::microseconds(int64At(result, row, 3)));
  return record;
}

}  // namespace

// Statements on the registry's connection; the caller holds the registry's mutex.
class PostgresSceneRegistry::Session {
 public:
  explicit Session(pg_conn* connection) : connection_(connection) {
    if (PQstatus(connection_) != CONNECTION_OK) PQreset(connection_);
  }

  /// Runs `sql` with text parameters (a null pointer is SQL NULL; `binary` marks bytea ones);
  /// the result, or a kStorage error with the server's message.
  RegistryResult<std::shared_ptr<PGresult>> run(const char* sql,
                                                const std::vector<const char*>& params = {},
                                                const std::vector<int>& lengths = {},
                                                const std::vector<int>& binary = {}) {
    PGresult* raw = PQexecParams(connection_, sql, static_cast<int>(params.size()), nullptr,
                                 params.data(), lengths.empty() ? nullptr : lengths.data(),
                                 binary.empty() ? nullptr : binary.data(), 0);
    std::shared_ptr<PGresult> result(raw, &PQclear);
    const ExecStatusType status = raw == nullptr ? PGRES_FATAL_ERROR : PQresultStatus(raw);
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      const std::string message = postgresMessage(connection_);
      return storageError(message.empty() ? "the database call failed" : message);
    }
    return result;
  }

  /// Several statements without parameters (schema creation).
  std::optional<RegistryError> script(const char* sql) {
    std::unique_ptr<PGresult, decltype(&PQclear)> result(PQexec(connection_, sql), &PQclear);
    if (result != nullptr && PQresultStatus(result.get()) == PGRES_COMMAND_OK) return std::nullopt;
    return storageError(postgresMessage(connection_));
  }

  /// run() inside BEGIN ... COMMIT: `body` returns an error to roll back.
  template <typename T, typename Body>
  RegistryResult<T> transaction(Body&& body) {
    if (auto begun = run("BEGIN"); !begun) return begun.error();
    RegistryResult<T> result = body();
    if (!result) {
      (void)run("ROLLBACK");
      return result;
    }
    if (auto committed = run("COMMIT"); !committed) return committed.error();
    return result;
  }

 private:
  pg_conn* connection_;
};

RegistryResult<std::unique_ptr<PostgresSceneRegistry>> PostgresSceneRegistry::open(
    const std::string& url) {
  pg_conn* connection = PQconnectdb(url.c_str());
  if (PQstatus(connection) != CONNECTION_OK) {
    const std::string message = postgresMessage(connection);
    PQfinish(connection);
    return storageError("cannot connect: " + message);
  }
  std::unique_ptr<PostgresSceneRegistry> registry(new PostgresSceneRegistry(connection));
  Session session(connection);
  const std::string lock = "SELECT pg_advisory_xact_lock(" + std::to_string(kSchemaLockKey) + ")";
  auto migrated = session.transaction<bool>([&]() -> RegistryResult<bool> {
    if (auto locked = session.run(lock.c_str()); !locked) return locked.error();
    if (auto made = session.run(
            "CREATE TABLE IF NOT EXISTS pto_schema_version (version integer NOT NULL)");
        !made) {
      return made.error();
    }
    auto found = session.run("SELECT max(version) FROM pto_schema_version");
    if (!found) return found.error();
    const PGresult* rows = found.value().get();
    const bool fresh = PQgetisnull(rows, 0, 0) != 0;
    const long long stored = fresh ? 0 : int64At(rows, 0, 0);
    if (stored > kSchemaVersion) {
      return storageError("the database's pto schema is version " + std::to_string(stored) +
                          ", newer than this server's " + std::to_string(kSchemaVersion));
    }
    if (auto failed = session.script(kCreateSchema)) return *failed;
    if (stored < kSchemaVersion) {
      const std::string note = "DELETE FROM pto_schema_version; INSERT INTO pto_schema_version "
                               "VALUES (" + std::to_string(kSchemaVersion) + ")";
      if (auto failed = session.script(note.c_str())) return *failed;
    }
    return true;
  });
  if (!migrated) return migrated.error();
  return registry;
}

PostgresSceneRegistry::~PostgresSceneRegistry() { PQfinish(connection_); }

RegistryResult<SceneRecord> PostgresSceneRegistry::put(const std::string& id,
                                                       const pto::v1::Scene& scene) {
  if (auto bad = checkSceneId(id)) return *bad;
  const std::string bytes = sceneSerialization(scene);
  SceneRecord record;
  record.id = id;
  record.digest = sha256Hex(bytes);
  const std::int64_t created = nowMicros();
  record.created = std::chrono::system_clock::time_point(std::chrono::microseconds(created));
  const std::lock_guard<std::mutex> lock(mutex_);
  Session session(connection_);
  return session.transaction<SceneRecord>([&]() -> RegistryResult<SceneRecord> {
    auto bumped = session.run(
        "INSERT INTO pto_scene_ids (id, last_version, live) VALUES ($1, 1, true) "
        "ON CONFLICT (id) DO UPDATE SET last_version = pto_scene_ids.last_version + 1, "
        "live = true RETURNING last_version",
        {id.c_str()});
    if (!bumped) return bumped.error();
    record.version = int64At(bumped.value().get(), 0, 0);
    const std::string version = std::to_string(record.version);
    const std::string created_text = std::to_string(created);
    auto inserted = session.run(
        "INSERT INTO pto_scenes (id, version, digest, created_us, scene) "
        "VALUES ($1, $2, $3, $4, $5)",
        {id.c_str(), version.c_str(), record.digest.c_str(), created_text.c_str(), bytes.data()},
        {0, 0, 0, 0, static_cast<int>(bytes.size())}, {0, 0, 0, 0, 1});
    if (!inserted) return inserted.error();
    auto versions = session.run(
        "SELECT version FROM pto_scenes WHERE id = $1 ORDER BY version", {id.c_str()});
    if (!versions) return versions.error();
    std::vector<std::int64_t> live;
    for (int row = 0; row < PQntuples(versions.value().get()); ++row) {
      live.push_back(int64At(versions.value().get(), row, 0));
    }
    for (const std::int64_t old : retention().toDrop(id, live)) {
      const std::string text = std::to_string(old);
      auto dropped = session.run("DELETE FROM pto_scenes WHERE id = $1 AND version = $2",
                                 {id.c_str(), text.c_str()});
      if (!dropped) return dropped.error();
    }
    return record;
  });
}

RegistryResult<StoredScene> PostgresSceneRegistry::get(const std::string& id,
                                                       std::optional<std::int64_t> version) const {
  if (auto bad = checkGetArguments(id, version)) return *bad;
  const std::lock_guard<std::mutex> lock(mutex_);
  Session session(connection_);
  const std::string version_text = version ? std::to_string(*version) : "";
  auto found = session.run(
      "SELECT id, version, digest, created_us, scene FROM pto_scenes "
      "WHERE id = $1 AND version = coalesce($2::bigint, "
      "(SELECT max(version) FROM pto_scenes WHERE id = $1))",
      {id.c_str(), version ? version_text.c_str() : nullptr});
  if (!found) return found.error();
  const PGresult* rows = found.value().get();
  if (PQntuples(rows) == 0) {
    if (!version) return noSuchScene(id);
    auto latest = session.run("SELECT max(version) FROM pto_scenes WHERE id = $1", {id.c_str()});
    if (!latest) return latest.error();
    if (PQgetisnull(latest.value().get(), 0, 0) != 0) return noSuchScene(id);
    return noSuchVersion(id, *version, int64At(latest.value().get(), 0, 0));
  }
  StoredScene stored;
  stored.record = recordAt(rows, 0);
  auto scene = std::make_shared<pto::v1::Scene>();
  if (!scene->ParseFromString(bytesAt(rows, 0, 4))) {
    return storageError("the stored bytes of scene '" + id + "' version " +
                        std::to_string(stored.record.version) + " do not parse");
  }
  stored.scene = std::move(scene);
  return stored;
}

RegistryResult<ScenePage> PostgresSceneRegistry::list(int page_size,
                                                      const std::string& page_token) const {
  if (auto bad = checkListArguments(page_size, page_token)) return *bad;
  const std::string limit = std::to_string(page_size + 1);
  const std::lock_guard<std::mutex> lock(mutex_);
  Session session(connection_);
  auto found = session.run(
      "SELECT DISTINCT ON (id) id, version, digest, created_us FROM pto_scenes "
      "WHERE id > $1 ORDER BY id, version DESC LIMIT $2::bigint",
      {page_token.c_str(), limit.c_str()});
  if (!found) return found.error();
  const PGresult* rows = found.value().get();
  ScenePage page;
  for (int row = 0; row < PQntuples(rows); ++row) {
    if (page.records.size() == static_cast<std::size_t>(page_size)) {
      page.next_page_token = page.records.back().id;
      break;
    }
    page.records.push_back(recordAt(rows, row));
  }
  return page;
}

RegistryResult<bool> PostgresSceneRegistry::remove(const std::string& id) {
  if (auto bad = checkSceneId(id)) return *bad;
  const std::lock_guard<std::mutex> lock(mutex_);
  Session session(connection_);
  return session.transaction<bool>([&]() -> RegistryResult<bool> {
    auto deleted = session.run("DELETE FROM pto_scenes WHERE id = $1", {id.c_str()});
    if (!deleted) return deleted.error();
    auto marked = session.run("UPDATE pto_scene_ids SET live = false WHERE id = $1", {id.c_str()});
    if (!marked) return marked.error();
    return std::atoi(PQcmdTuples(deleted.value().get())) > 0;
  });
}

std::size_t PostgresSceneRegistry::size() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  Session session(connection_);
  auto counted = session.run("SELECT count(DISTINCT id) FROM pto_scenes");
  if (!counted) return 0;
  return static_cast<std::size_t>(int64At(counted.value().get(), 0, 0));
}

}  // namespace pto::server
