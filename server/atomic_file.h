#pragma once

// Crash-safe file writes for the server's data directory (the scene registry's versions, the
// roadmap cache's files): a temporary file beside the target, fsync, rename, fsync of the
// directory. A crash leaves the old file or the new one, and perhaps a temporary (whose name
// holds kTempMarker) that the owner deletes at its next start.

#include <optional>
#include <string>

namespace pto::server {

/// Temporary files are named ".<name><kTempMarker>XXXXXX".
inline constexpr char kTempMarker[] = ".tmp-";

/// What failed: `what` ("cannot sync") on `path`, with errno `error_number`.
struct FileError {
  std::string what;
  std::string path;
  int error_number = 0;
};

/// fsync of a directory, so that entries created, renamed or deleted in it are durable; 0 or
/// the errno.
[[nodiscard]] int syncDirectory(const std::string& dir);

/// Writes `bytes` to dir/name atomically (above). On failure the temporary file is removed.
[[nodiscard]] std::optional<FileError> writeFileAtomically(const std::string& dir,
                                                           const std::string& name,
                                                           const std::string& bytes);

}  // namespace pto::server
