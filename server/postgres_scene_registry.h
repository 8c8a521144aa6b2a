#pragma once

// A SceneRegistry in PostgreSQL (pto-server --database-url): the store that replicas share.
//
// Schema (created or migrated by open(), under an advisory lock so that replicas starting
// together agree; the version is in pto_schema_version):
//
//   pto_scene_ids(id text COLLATE "C" PRIMARY KEY, last_version bigint, live boolean)
//   pto_scenes(id text COLLATE "C", version bigint, digest text, created_us bigint,
//              scene bytea, PRIMARY KEY (id, version))
//
//   pto_jobs, pto_job_seq (version 2): the job queue that replicas share, postgres_job_store.h
//
// pto_scene_ids keeps each id's highest version ever used, removed ids included, so version
// numbers are never reused. A put is one transaction: the id's row is bumped with
// INSERT ... ON CONFLICT DO UPDATE ... RETURNING last_version (which locks the row: concurrent
// puts of one id, from any replica, get distinct versions), the version row is inserted, and the
// retention drops old versions. remove() marks the id not live and deletes its versions. Scene
// bytes are sceneSerialization(scene); list() pages by id in byte order (COLLATE "C"), the token
// being the last id of the previous page, as the embedded registries do.
//
// One connection, used under a mutex (a registry call is one or a few short statements); a
// broken connection is reset before the next call. Database failures are kStorage errors with
// field "database_url" and the server's message.

#include <memory>
#include <mutex>
#include <string>

#include "pto/server/scene_registry.h"

struct pg_conn;

namespace pto::server {

class PostgresSceneRegistry final : public SceneRegistry {
 public:
  /// The schema version this build writes and reads.
  /// 1: scenes; 2: and jobs (pto_jobs, pto_job_seq: postgres_job_store.h).
  static constexpr int kSchemaVersion = 2;

  /// Connects to `url` (a libpq connection URI or "key=value" string) and creates or migrates
  /// the schema. Errors: kStorage "database_url" (cannot connect, or a schema newer than
  /// kSchemaVersion).
  [[nodiscard]] static RegistryResult<std::unique_ptr<PostgresSceneRegistry>> open(
      const std::string& url);
  ~PostgresSceneRegistry() override;

  [[nodiscard]] RegistryResult<SceneRecord> put(const std::string& id,
                                                const pto::v1::Scene& scene) override;
  [[nodiscard]] RegistryResult<StoredScene> get(
      const std::string& id, std::optional<std::int64_t> version) const override;
  [[nodiscard]] RegistryResult<ScenePage> list(int page_size,
                                               const std::string& page_token) const override;
  [[nodiscard]] RegistryResult<bool> remove(const std::string& id) override;
  [[nodiscard]] std::size_t size() const override;

 private:
  explicit PostgresSceneRegistry(pg_conn* connection) : connection_(connection) {}
  class Session;

  mutable std::mutex mutex_;
  pg_conn* connection_;  // guarded by mutex_
};

}  // namespace pto::server
