#include "pto/server/roadmap_store.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "pto/core/base/errors.h"
#include "pto/core/base/log.h"
#include "pto/io/read_file.h"
#include "pto/io/roadmap_snapshot_file.h"
#include "pto/server/atomic_file.h"
#include "pto/server/roadmap_cache.h"
#include "pto/server/scene_registry.h"

namespace pto::server {
namespace {

namespace fs = std::filesystem;

constexpr char kSuffix[] = ".roadmap";
// Open reads this much of each file for its header (a key is a scene id, a version and a
// serialized PlannerOptions: well under it).
constexpr std::size_t kHeaderPrefixBytes = 64 * 1024;

std::string nameOf(const std::string& key) { return sha256Hex(key) + kSuffix; }

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

constexpr char kLockName[] = ".lock";

// Takes dir/.lock exclusively and writes this process's id into it; the descriptor. Throws naming
// the directory and the holder when another store holds it.
int lockDirectory(const std::string& dir) {
  const std::string path = dir + "/" + kLockName;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd);
    if (error != EWOULDBLOCK) {
      throw std::runtime_error("cannot lock " + path + ": " + std::strerror(error));
    }
    const std::string holder = io::readWholeFile(path).value_or("").substr(0, 20);
    throw std::runtime_error("directory " + dir + " is in use by another pto-server" +
                             (holder.empty() ? "" : " (process " + holder + ")") +
                             ": each server needs a roadmap directory of its own");
  }
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd, 0) != 0 ||
      ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    core::log::warn("event=roadmap_lock_unnoted file=" + path + " reason=\"" +
                    std::strerror(errno) + "\"");
  }
  return fd;
}

std::string headerPrefix(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string prefix(kHeaderPrefixBytes, '\0');
  in.read(prefix.data(), static_cast<std::streamsize>(prefix.size()));
  prefix.resize(static_cast<std::size_t>(std::max<std::streamsize>(0, in.gcount())));
  return prefix;
}

}  // namespace

std::unique_ptr<RoadmapStore> RoadmapStore::open(Options options) {
  std::error_code error;
  fs::create_directories(options.dir, error);
  if (error || !fs::is_directory(options.dir)) {
    throw std::runtime_error("cannot create directory " + options.dir + ": " +
                             (error ? error.message() : "not a directory"));
  }
  const int lock = lockDirectory(options.dir);
  std::unique_ptr<RoadmapStore> store(new RoadmapStore(std::move(options)));
  store->lock_fd_ = lock;
  store->scan();
  store->writer_ = std::thread([s = store.get()] { s->writerLoop(); });
  return store;
}

RoadmapStore::~RoadmapStore() {
  flush();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_.notify_all();
  if (writer_.joinable()) writer_.join();
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

std::string RoadmapStore::pathOf(const std::string& key) const {
  return options_.dir + "/" + nameOf(key);
}

std::string RoadmapStore::mismatch(const std::string& name, const std::string& file_key,
                                   const std::string& build, const std::string& digest) const {
  if (build != options_.build) return "written by build '" + build + "', not this one";
  if (name != nameOf(file_key)) return "written for another key";
  const std::optional<RoadmapKeyParts> parts = parseRoadmapKey(file_key);
  if (!parts) return "its key is not a roadmap key";
  const std::optional<std::string> now =
      options_.digest ? options_.digest(parts->scene_id, parts->version) : std::nullopt;
  if (!now) return "scene '" + parts->scene_id + "' version " + std::to_string(parts->version) +
                   " is gone";
  if (*now != digest) return "written for another content of its scene version";
  return "";
}

void RoadmapStore::refuse(const std::string& name, const std::string& why) {
  core::log::warn("event=roadmap_file_refused file=" + name + " reason=\"" + why + "\"");
  ++stats_.load_failures;
  ::unlink((options_.dir + "/" + name).c_str());
  const auto it = files_.find(name);
  if (it != files_.end()) {
    stats_.disk_bytes -= it->second.bytes;
    files_.erase(it);
  }
}

void RoadmapStore::scan() {
  std::vector<std::pair<fs::file_time_type, std::string>> found;
  std::error_code error;
  for (const fs::directory_entry& e : fs::directory_iterator(options_.dir, error)) {
    const std::string name = e.path().filename().string();
    if (name[0] == '.' && name.find(kTempMarker) != std::string::npos) {
      ::unlink(e.path().c_str());  // a write a crash interrupted
      continue;
    }
    if (!endsWith(name, kSuffix) || !e.is_regular_file()) continue;  // not ours: left alone
    std::string why;
    try {
      const io::RoadmapFileHeader h = io::decodeRoadmapFileHeader(headerPrefix(e.path().string()));
      why = mismatch(name, h.key, h.build, h.scene_digest);
    } catch (const core::InvalidInputError& x) {
      why = x.what();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (!why.empty()) {
      refuse(name, why);
      continue;
    }
    found.emplace_back(e.last_write_time(), name);
    files_[name].bytes = static_cast<std::size_t>(e.file_size());
    stats_.disk_bytes += files_[name].bytes;
  }
  if (error) throw std::runtime_error("cannot read directory " + options_.dir + ": " + error.message());
  std::sort(found.begin(), found.end());
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [time, name] : found) files_[name].order = next_order_++;
  trim("");
  stats_.files = files_.size();
}

std::optional<RoadmapStore::Entry> RoadmapStore::load(const std::string& key) {
  const std::string name = nameOf(key);
  const std::optional<std::string> bytes = io::readWholeFile(options_.dir + "/" + name);
  if (!bytes) return std::nullopt;
  std::string why;
  try {
    io::RoadmapFile file = io::decodeRoadmapFile(*bytes);
    why = file.header.key != key ? "written for another key"
                                 : mismatch(name, file.header.key, file.header.build,
                                            file.header.scene_digest);
    if (why.empty()) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.loads;
      return Entry{std::make_shared<const core::RoadmapSnapshot>(std::move(file.snapshot)),
                   std::make_shared<const std::vector<core::Configuration>>(std::move(file.extra))};
    }
  } catch (const core::InvalidInputError& e) {
    why = e.what();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  refuse(name, why);
  stats_.files = files_.size();
  return std::nullopt;
}

void RoadmapStore::save(const std::string& key, Entry entry) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_[key] = std::move(entry);
  }
  work_.notify_one();
}

void RoadmapStore::flush() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [&] { return pending_.empty() && !writing_; });
}

RoadmapStore::Stats RoadmapStore::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void RoadmapStore::writerLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    work_.wait(lock, [&] { return stopping_ || !pending_.empty(); });
    if (pending_.empty()) return;  // stopping, and everything written
    auto node = pending_.extract(pending_.begin());
    writing_ = true;
    lock.unlock();
    write(node.key(), node.mapped());
    lock.lock();
    writing_ = false;
    idle_.notify_all();
  }
}

void RoadmapStore::write(const std::string& key, const Entry& entry) {
  const std::optional<RoadmapKeyParts> parts = parseRoadmapKey(key);
  const std::optional<std::string> digest =
      parts && options_.digest ? options_.digest(parts->scene_id, parts->version) : std::nullopt;
  if (!digest) return;  // the scene version is gone: nothing to keep
  const std::string name = nameOf(key);
  const std::string bytes =
      io::encodeRoadmapFile({options_.build, key, *digest}, *entry.snapshot, *entry.extra);
  const std::optional<FileError> error = writeFileAtomically(options_.dir, name, bytes);
  std::lock_guard<std::mutex> lock(mutex_);
  if (error) {
    ++stats_.write_failures;
    core::log::warn("event=roadmap_file_write_failed file=" + name + " reason=\"" + error->what +
                    " " + error->path + ": " + std::strerror(error->error_number) + "\"");
    return;
  }
  ++stats_.writes;
  stats_.bytes_written += bytes.size();
  File& file = files_[name];
  stats_.disk_bytes = stats_.disk_bytes - file.bytes + bytes.size();
  file.bytes = bytes.size();
  file.order = next_order_++;
  trim(name);
  stats_.files = files_.size();
}

void RoadmapStore::trim(const std::string& keep) {
  if (options_.max_bytes == 0) return;
  const auto remove = [this](std::map<std::string, File>::iterator it) {
    ::unlink((options_.dir + "/" + it->first).c_str());
    stats_.disk_bytes -= it->second.bytes;
    ++stats_.files_removed;
    files_.erase(it);
  };
  // A file larger than the whole bound is not kept; otherwise the oldest written go first.
  const auto kept = files_.find(keep);
  if (kept != files_.end() && kept->second.bytes > options_.max_bytes) remove(kept);
  while (stats_.disk_bytes > options_.max_bytes && !files_.empty()) {
    auto oldest = files_.end();
    for (auto it = files_.begin(); it != files_.end(); ++it) {
      if (it->first == keep) continue;
      if (oldest == files_.end() || it->second.order < oldest->second.order) oldest = it;
    }
    if (oldest == files_.end()) break;
    remove(oldest);
  }
}

}  // namespace pto::server
