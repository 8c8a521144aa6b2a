#include "pto/server/file_scene_registry.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <utility>
#include <variant>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/wire_format_lite.h>

#include "pto/core/base/log.h"
#include "pto/server/atomic_file.h"

namespace pto::server {
namespace {

namespace fs = std::filesystem;
using google::protobuf::internal::WireFormatLite;

constexpr char kScenesDir[] = "scenes";
constexpr char kTombstone[] = "removed";
constexpr char kVersionSuffix[] = ".pb";

// Envelope field numbers (see the header).
constexpr int kFieldScene = 1;
constexpr int kFieldCreated = 2;
constexpr int kFieldSha256 = 3;
constexpr int kFieldId = 4;
constexpr int kFieldVersion = 5;

RegistryError storageError(const std::string& what, const std::string& path, int error_number) {
  return RegistryError{RegistryErrorCode::kStorage, "data_dir",
                       what + " " + path + ": " + std::strerror(error_number)};
}

// The atomic write (atomic_file.h), failing as a kStorage error.
std::optional<RegistryError> writeAtomically(const std::string& dir, const std::string& name,
                                             const std::string& bytes) {
  if (auto e = writeFileAtomically(dir, name, bytes)) {
    return storageError(e->what, e->path, e->error_number);
  }
  return std::nullopt;
}

// mkdir that accepts an existing directory; syncs the parent when it creates one.
std::optional<RegistryError> makeDirectory(const std::string& dir, const std::string& parent) {
  if (::mkdir(dir.c_str(), 0755) == 0) {
    if (const int e = syncDirectory(parent); e != 0) return storageError("cannot sync", parent, e);
    return std::nullopt;
  }
  const int error_number = errno;
  struct stat info {};
  if (error_number == EEXIST && ::stat(dir.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
    return std::nullopt;
  }
  return storageError("cannot create directory", dir,
                      error_number == EEXIST ? ENOTDIR : error_number);
}

std::string encodeEnvelope(const SceneRecord& record, const std::string& scene_bytes) {
  std::string out;
  {
    google::protobuf::io::StringOutputStream string_stream(&out);
    google::protobuf::io::CodedOutputStream coded(&string_stream);
    const auto writeBytes = [&](int field, const std::string& value) {
      coded.WriteTag(WireFormatLite::MakeTag(field, WireFormatLite::WIRETYPE_LENGTH_DELIMITED));
      coded.WriteVarint32(static_cast<std::uint32_t>(value.size()));
      coded.WriteString(value);
    };
    const auto writeInt = [&](int field, std::int64_t value) {
      coded.WriteTag(WireFormatLite::MakeTag(field, WireFormatLite::WIRETYPE_VARINT));
      coded.WriteVarint64(static_cast<std::uint64_t>(value));
    };
    const auto micros = std::chrono::duration_cast<std::chrono::microseconds>(
                            record.created.time_since_epoch())
                            .count();
    writeBytes(kFieldScene, scene_bytes);
    writeInt(kFieldCreated, micros);
    writeBytes(kFieldSha256, record.digest);
    writeBytes(kFieldId, record.id);
    writeInt(kFieldVersion, record.version);
  }
  return out;
}

// Decodes and verifies a version file's contents; the reason it is unusable otherwise.
std::variant<StoredScene, std::string> decodeEnvelope(const std::string& bytes,
                                                      const std::string& id,
                                                      std::int64_t version) {
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                            static_cast<int>(bytes.size()));
  std::optional<std::string> scene_bytes, sha256, stored_id;
  std::optional<std::int64_t> created, stored_version;
  const auto readBytes = [&](std::optional<std::string>* value) {
    std::uint32_t size = 0;
    std::string s;
    if (!in.ReadVarint32(&size) || !in.ReadString(&s, static_cast<int>(size))) return false;
    *value = std::move(s);
    return true;
  };
  const auto readInt = [&](std::optional<std::int64_t>* value) {
    std::uint64_t v = 0;
    if (!in.ReadVarint64(&v)) return false;
    *value = static_cast<std::int64_t>(v);
    return true;
  };
  while (const std::uint32_t tag = in.ReadTag()) {
    const int field = WireFormatLite::GetTagFieldNumber(tag);
    const auto type = WireFormatLite::GetTagWireType(tag);
    bool ok = true;
    if (field == kFieldScene && type == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      ok = readBytes(&scene_bytes);
    } else if (field == kFieldSha256 && type == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      ok = readBytes(&sha256);
    } else if (field == kFieldId && type == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      ok = readBytes(&stored_id);
    } else if (field == kFieldCreated && type == WireFormatLite::WIRETYPE_VARINT) {
      ok = readInt(&created);
    } else if (field == kFieldVersion && type == WireFormatLite::WIRETYPE_VARINT) {
      ok = readInt(&stored_version);
    } else {
      ok = WireFormatLite::SkipField(&in, tag);  // a field of a later writer
    }
    if (!ok) return std::string("not a complete envelope (truncated?)");
  }
  if (!in.ConsumedEntireMessage() || in.CurrentPosition() != static_cast<int>(bytes.size())) {
    return std::string("not a valid envelope");
  }
  if (!scene_bytes || !sha256 || !stored_id || !created || !stored_version) {
    return std::string("envelope lacks a field (truncated?)");
  }
  if (*stored_id != id || *stored_version != version) {
    return "envelope is of " + *stored_id + " version " + std::to_string(*stored_version);
  }
  if (sha256Hex(*scene_bytes) != *sha256) return std::string("checksum mismatch");
  auto scene = std::make_shared<pto::v1::Scene>();
  if (!scene->ParseFromString(*scene_bytes)) return std::string("scene does not parse");
  StoredScene stored;
  stored.record.id = id;
  stored.record.version = version;
  stored.record.digest = *sha256;
  stored.record.created =
      std::chrono::system_clock::time_point(std::chrono::microseconds(*created));
  stored.scene = std::move(scene);
  return stored;
}

// The version of a file name "<digits>.pb", or nothing.
std::optional<std::int64_t> versionOfFileName(const std::string& name) {
  const std::size_t suffix = sizeof(kVersionSuffix) - 1;
  if (name.size() <= suffix || name.size() > suffix + 18 ||
      name.compare(name.size() - suffix, suffix, kVersionSuffix) != 0) {
    return std::nullopt;
  }
  std::int64_t version = 0;
  for (std::size_t i = 0; i + suffix < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return std::nullopt;
    version = version * 10 + (name[i] - '0');
  }
  if (version < 1 || name[0] == '0') return std::nullopt;
  return version;
}

std::optional<std::string> readFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::string bytes;
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      return std::nullopt;
    }
    if (n == 0) break;
    bytes.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return bytes;
}

}  // namespace

FileSceneRegistry::FileSceneRegistry(std::string data_dir) : data_dir_(std::move(data_dir)) {}

RegistryResult<std::unique_ptr<FileSceneRegistry>> FileSceneRegistry::open(
    const std::string& data_dir) {
  if (data_dir.empty()) {
    return RegistryError{RegistryErrorCode::kInvalidArgument, "data_dir", "must not be empty"};
  }
  std::unique_ptr<FileSceneRegistry> registry(new FileSceneRegistry(data_dir));
  if (auto error = registry->load()) return *std::move(error);
  return registry;
}

std::string FileSceneRegistry::sceneDir(const std::string& id) const {
  return data_dir_ + "/" + kScenesDir + "/" + id;
}

std::optional<RegistryError> FileSceneRegistry::load() {
  std::error_code ec;
  fs::create_directories(data_dir_, ec);
  if (ec) return storageError("cannot create directory", data_dir_, ec.value());
  const std::string scenes = data_dir_ + "/" + kScenesDir;
  if (auto error = makeDirectory(scenes, data_dir_)) return error;

  fs::directory_iterator ids(scenes, ec);
  if (ec) return storageError("cannot read directory", scenes, ec.value());
  for (; ids != fs::directory_iterator(); ids.increment(ec)) {
    const fs::directory_entry& id_entry = *ids;
    const std::string id = id_entry.path().filename().string();
    const std::string dir = id_entry.path().string();
    std::error_code type_ec;
    if (checkSceneId(id) || !id_entry.is_directory(type_ec)) {
      skip(dir, "not a scene directory");
      continue;
    }
    loadSceneDirectory(id, dir);
  }
  if (ec) return storageError("cannot read directory", scenes, ec.value());
  core::log::info("scene registry: loaded " + std::to_string(load_report_.versions_loaded) +
                  " versions of " + std::to_string(load_report_.ids_loaded) + " scenes from " +
                  data_dir_ + (load_report_.skipped.empty()
                                   ? std::string()
                                   : ", skipped " + std::to_string(load_report_.skipped.size()) +
                                         " files"));
  return std::nullopt;
}

void FileSceneRegistry::skip(const std::string& path, const std::string& reason) {
  core::log::warn("scene registry: skipping " + path + ": " + reason);
  load_report_.skipped.push_back(path + ": " + reason);
}

void FileSceneRegistry::loadSceneDirectory(const std::string& id, const std::string& dir) {
  std::int64_t removed_through = 0;
  std::vector<std::pair<std::int64_t, std::string>> versions;
  std::error_code dir_ec;
  fs::directory_iterator files(dir, dir_ec);
  for (; !dir_ec && files != fs::directory_iterator(); files.increment(dir_ec)) {
    const fs::directory_entry& file = *files;
    const std::string name = file.path().filename().string();
    const std::string path = file.path().string();
    if (name == kTombstone) {
      const auto text = readFile(path);
      char* end = nullptr;
      const long long v = text ? std::strtoll(text->c_str(), &end, 10) : 0;
      if (!text || end == text->c_str() || v < 1) {
        skip(path, "unreadable tombstone");
      } else {
        removed_through = std::max<std::int64_t>(removed_through, v);
      }
    } else if (const auto version = versionOfFileName(name)) {
      versions.emplace_back(*version, path);
    } else if (name[0] == '.' && name.find(kTempMarker) != std::string::npos) {
      std::error_code remove_ec;
      fs::remove(file.path(), remove_ec);
      skip(path, remove_ec ? "stray temporary file (could not delete it)"
                           : "stray temporary file (deleted)");
    } else {
      skip(path, "unknown file");
    }
  }
  if (dir_ec) skip(dir, std::string("cannot read all of it: ") + dir_ec.message());
  index_.noteRemovedThrough(id, removed_through);
  loadVersions(id, std::move(versions), removed_through);
  if (index_.latestVersion(id) > 0) ++load_report_.ids_loaded;
}

void FileSceneRegistry::loadVersions(const std::string& id,
                                     std::vector<std::pair<std::int64_t, std::string>> versions,
                                     std::int64_t removed_through) {
  std::sort(versions.begin(), versions.end());
  for (const auto& [version, path] : versions) {
    if (version <= removed_through) {  // left by an interrupted remove()
      std::error_code remove_ec;
      fs::remove(path, remove_ec);
      core::log::debug("scene registry: deleted removed version " + path);
      continue;
    }
    const auto bytes = readFile(path);
    if (!bytes) {
      skip(path, "cannot read");
    } else {
      auto decoded = decodeEnvelope(*bytes, id, version);
      if (auto* reason = std::get_if<std::string>(&decoded)) {
        skip(path, *reason);
      } else {
        index_.insert(std::get<StoredScene>(std::move(decoded)));
        ++load_report_.versions_loaded;
        continue;
      }
    }
    index_.reserveThrough(id, version);  // never reuse the number of a skipped file
  }
}

RegistryResult<SceneRecord> FileSceneRegistry::put(const std::string& id,
                                                   const pto::v1::Scene& scene) {
  if (auto bad = checkSceneId(id)) return *bad;
  const std::string bytes = sceneSerialization(scene);
  StoredScene stored;
  stored.record.id = id;
  stored.record.digest = sha256Hex(bytes);
  stored.record.created = std::chrono::time_point_cast<std::chrono::microseconds>(
      std::chrono::system_clock::now());
  stored.scene = std::make_shared<const pto::v1::Scene>(scene);

  const std::lock_guard<std::mutex> write_lock(write_mutex_);
  {
    const std::lock_guard<std::mutex> lock(index_mutex_);
    stored.record.version = index_.nextVersion(id);
  }
  const std::string dir = sceneDir(id);
  if (auto error = makeDirectory(dir, data_dir_ + "/" + kScenesDir)) return *std::move(error);
  if (auto error = writeAtomically(
          dir, std::to_string(stored.record.version) + kVersionSuffix,
          encodeEnvelope(stored.record, bytes))) {
    return *std::move(error);
  }
  SceneRecord record = stored.record;
  std::vector<std::int64_t> dropped;
  {
    const std::lock_guard<std::mutex> lock(index_mutex_);
    index_.insert(std::move(stored));
    dropped = index_.applyRetention(id, retention());
  }
  // Deleting can fail harmlessly: a file left behind is loaded again at start and dropped by
  // the id's next put.
  for (const std::int64_t version : dropped) {
    std::error_code ec;
    std::filesystem::remove(dir + "/" + std::to_string(version) + kVersionSuffix, ec);
  }
  return record;
}

RegistryResult<StoredScene> FileSceneRegistry::get(const std::string& id,
                                                   std::optional<std::int64_t> version) const {
  const std::lock_guard<std::mutex> lock(index_mutex_);
  return index_.get(id, version);
}

RegistryResult<ScenePage> FileSceneRegistry::list(int page_size,
                                                  const std::string& page_token) const {
  const std::lock_guard<std::mutex> lock(index_mutex_);
  return index_.list(page_size, page_token);
}

RegistryResult<bool> FileSceneRegistry::remove(const std::string& id) {
  if (auto bad = checkSceneId(id)) return *bad;
  const std::lock_guard<std::mutex> write_lock(write_mutex_);
  std::int64_t latest = 0;
  {
    const std::lock_guard<std::mutex> lock(index_mutex_);
    latest = index_.latestVersion(id);
  }
  if (latest == 0) return false;
  const std::string dir = sceneDir(id);
  // The tombstone is the commit point: once it is on disk, versions up to `latest` are gone.
  if (auto error = writeAtomically(dir, kTombstone, std::to_string(latest) + "\n")) {
    return *std::move(error);
  }
  {
    const std::lock_guard<std::mutex> lock(index_mutex_);
    index_.remove(id);
  }
  // Deleting can fail harmlessly: the tombstone hides what is left, and the next load deletes it.
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    const auto version = versionOfFileName(it->path().filename().string());
    if (!version || *version > latest) continue;
    std::error_code remove_ec;
    if (!fs::remove(it->path(), remove_ec) && remove_ec) {
      core::log::warn("scene registry: cannot delete " + it->path().string() + ": " +
                      remove_ec.message());
    }
  }
  if (const int e = syncDirectory(dir); e != 0) {
    core::log::warn("scene registry: cannot sync " + dir + ": " + std::strerror(e));
  }
  return true;
}

}  // namespace pto::server
