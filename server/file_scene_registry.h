#pragma once

// The embedded, persistent SceneRegistry: one file per scene version under a data directory,
// written atomically and loaded at start, so a restart loses nothing.
//
// Layout (under data_dir):
//   scenes/<id>/<version>.pb   one version: a binary protobuf envelope (below)
//   scenes/<id>/removed        tombstone: the decimal number of the last version removed
//   scenes/<id>/.<name>.tmp-*  a write in progress (or left by a crash)
//
// Envelope, wire-compatible with
//   message StoredSceneVersion {
//     bytes scene = 1;                // sceneSerialization(scene), pto.v1.Scene
//     int64 created_unix_micros = 2;
//     string sha256 = 3;              // lower-case hex SHA-256 of `scene`, checked at load
//     string id = 4;                  // must match the directory
//     int64 version = 5;              // must match the file name
//   }
// The checksum makes a torn or truncated file detectable even where protobuf would parse it.
//
// Writes: a temporary file in the target directory, fsync, rename, fsync of the directory
// (and of scenes/ when an id's directory is created). remove() writes the tombstone atomically
// first (the commit point) and then deletes the version files; the directory and the tombstone
// stay so that versions never repeat. Version files at or below a tombstone (an interrupted
// remove) are deleted at load.
//
// Load: stray temporary files are deleted, files that fail to read, parse or verify are skipped
// (and left on disk; their version numbers are not reused); each is logged (pto::core::log) and
// listed in loadReport().
//
// Mutations are serialized (one at a time, disk I/O included); reads never wait for disk I/O.
// A failed write returns kStorage naming the path and leaves the registry as it was.

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "pto/server/scene_index.h"
#include "pto/server/scene_registry.h"

namespace pto::server {

/// Thread safe. Not copyable or movable. Two registries must not share a data directory.
class FileSceneRegistry final : public SceneRegistry {
 public:
  /// What loading found besides good versions.
  struct LoadReport {
    int versions_loaded = 0;
    int ids_loaded = 0;                 ///< Ids with at least one live version.
    std::vector<std::string> skipped;   ///< "path: reason", for stray, corrupt or unknown files.
  };

  /// Creates data_dir (and data_dir/scenes) if needed and loads every stored version. Errors:
  /// kStorage (field "data_dir") naming the path when the directory cannot be created or read.
  [[nodiscard]] static RegistryResult<std::unique_ptr<FileSceneRegistry>> open(
      const std::string& data_dir);

  [[nodiscard]] RegistryResult<SceneRecord> put(const std::string& id,
                                                const pto::v1::Scene& scene) override;
  [[nodiscard]] RegistryResult<StoredScene> get(
      const std::string& id, std::optional<std::int64_t> version = std::nullopt) const override;
  [[nodiscard]] RegistryResult<ScenePage> list(int page_size,
                                               const std::string& page_token) const override;
  [[nodiscard]] RegistryResult<bool> remove(const std::string& id) override;
  [[nodiscard]] std::size_t size() const override {
    const std::lock_guard<std::mutex> lock(index_mutex_);
    return index_.liveIds();
  }

  [[nodiscard]] const std::string& dataDir() const { return data_dir_; }
  [[nodiscard]] const LoadReport& loadReport() const { return load_report_; }

 private:
  explicit FileSceneRegistry(std::string data_dir);
  [[nodiscard]] std::optional<RegistryError> load();
  /// One scene's directory: its tombstone, its versions (in order), stray and unknown files.
  void loadSceneDirectory(const std::string& id, const std::string& dir);
  void loadVersions(const std::string& id, std::vector<std::pair<std::int64_t, std::string>> versions,
                    std::int64_t removed_through);
  /// Notes a file that loading skips, and why, in the log and loadReport().
  void skip(const std::string& path, const std::string& reason);
  [[nodiscard]] std::string sceneDir(const std::string& id) const;

  const std::string data_dir_;
  LoadReport load_report_;
  std::mutex write_mutex_;          // serializes mutations; taken before index_mutex_
  mutable std::mutex index_mutex_;  // guards index_
  internal::SceneIndex index_;
};

}  // namespace pto::server
