#pragma once

// Where the roadmap cache's entries persist (roadmapDir(options): --roadmap-dir, or
// DATA_DIR/roadmaps; none with --roadmap-cache-persist=false): one file per cache key, so that a
// restarted server starts warm (docs/service.md, "Roadmap cache").
//
// Layout (under dir):
//   <sha256 of the key>.roadmap      one entry: io::encodeRoadmapFile (magic, format, the build,
//                                    the key, the scene version's digest, the roadmap, its
//                                    extra configurations, a checksum)
//   .<name>.tmp-*                    a write in progress (or left by a crash)
//   .lock                            held (flock) by the store using the directory; it holds that
//                                    process's id
//
// Writes: save() queues the entry and returns; one writer thread writes the newest queued entry
// of each key (a key saved again while queued is written once), to a temporary file, fsync,
// rename, fsync of the directory (the scene registry's atomic write). flush() waits for the
// queue; the destructor flushes.
//
// Reads: load(key) reads the key's file and uses it only when it decodes (checksum, ranges), was
// written for exactly this key by this build, and names the digest the scene version has now
// (`digest`); anything else (corrupt, truncated, foreign, stale) is logged as a warning, counted
// (load_failures) and the file removed, never thrown.
//
// One store per directory: open takes an exclusive flock on dir/.lock, held until the store is
// destroyed (the kernel drops it when the process dies), and throws while another store, of this
// process or another, holds it. Two servers sharing a directory would each delete the other's
// writes in progress at start, bound the disk by their own files only, and (two builds, in a
// rolling upgrade) delete each other's files as foreign.
//
// Open: deletes temporaries, and files whose header does not decode or whose build, name or
// scene version (gone, or another digest) does not match (a removed version's files go at the
// next start). Disk bound `max_bytes`: past it the oldest written files are deleted (a file
// larger than the bound is not kept). Thread safe.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "pto/core/planning/roadmap_snapshot.h"
#include "pto/core/world/configuration.h"

namespace pto::server {

class RoadmapStore {
 public:
  struct Options {
    std::string dir;
    std::size_t max_bytes = 0;  ///< disk bound (0: none)
    std::string build;          ///< the server's version: files of another build are not used
    /// The digest (SceneRecord::digest) of a stored scene version, nullopt when it is gone.
    std::function<std::optional<std::string>(const std::string& scene_id, std::int64_t version)>
        digest;
  };
  struct Stats {
    std::uint64_t loads = 0;          ///< entries loaded from files
    std::uint64_t load_failures = 0;  ///< files refused (and removed) at load or open
    std::uint64_t writes = 0;
    std::uint64_t write_failures = 0;
    std::uint64_t bytes_written = 0;
    std::uint64_t files_removed = 0;  ///< by the disk bound or a gone scene version
    std::size_t files = 0;
    std::size_t disk_bytes = 0;
  };
  struct Entry {
    std::shared_ptr<const core::RoadmapSnapshot> snapshot;
    std::shared_ptr<const std::vector<core::Configuration>> extra;
  };

  /// Creates `dir` if needed, locks it, cleans it (above) and starts the writer. Throws
  /// std::runtime_error naming the directory when it cannot be created, read or locked, or when
  /// another store holds it.
  [[nodiscard]] static std::unique_ptr<RoadmapStore> open(Options options);
  ~RoadmapStore();
  RoadmapStore(const RoadmapStore&) = delete;
  RoadmapStore& operator=(const RoadmapStore&) = delete;

  /// The entry persisted for `key`, or nullopt (no file, or a refused one).
  [[nodiscard]] std::optional<Entry> load(const std::string& key);
  /// Queues `entry` to be written as `key`'s file.
  void save(const std::string& key, Entry entry);
  /// Waits until every entry saved so far is written.
  void flush();
  [[nodiscard]] Stats stats() const;
  /// The file of `key` (for tests and logs).
  [[nodiscard]] std::string pathOf(const std::string& key) const;

 private:
  explicit RoadmapStore(Options options) : options_(std::move(options)) {}
  void scan();
  void writerLoop();
  void write(const std::string& key, const Entry& entry);
  /// Why a file named `name` whose header says `file_key`, `build` and `digest` is not to be
  /// used ("" when it is): another build, a name that is not the key's, or a scene version that
  /// is gone or has another digest now.
  [[nodiscard]] std::string mismatch(const std::string& name, const std::string& file_key,
                                     const std::string& build, const std::string& digest) const;
  /// Logs and removes a refused file; mutex_ held.
  void refuse(const std::string& name, const std::string& why);
  void trim(const std::string& keep);  // mutex_ held: the disk bound

  struct File {
    std::size_t bytes = 0;
    std::uint64_t order = 0;  ///< write order (older first)
  };
  const Options options_;
  mutable std::mutex mutex_;
  std::condition_variable work_, idle_;
  std::map<std::string, Entry> pending_;  // by key
  bool writing_ = false;
  bool stopping_ = false;
  std::map<std::string, File> files_;  // by file name
  std::uint64_t next_order_ = 0;
  Stats stats_;
  std::thread writer_;
  int lock_fd_ = -1;  ///< dir/.lock, flock held; closed last
};

}  // namespace pto::server
