#pragma once

// The one whole-file read (target pto::io_files, no dependencies): scene files, the URDF files
// they name, PEM and token files. Callers word their own error, naming the field or flag at fault.

#include <filesystem>
#include <optional>
#include <string>

namespace pto::io {

/// The bytes of the file at `path`, or nullopt when it is a directory, cannot be opened or cannot
/// be read to its end.
[[nodiscard]] std::optional<std::string> readWholeFile(const std::filesystem::path& path);

/// Where a file that the file at `file` names as `name` is: `name` itself when absolute, else
/// relative to `file`'s directory (how a scene file names its URDF and sphere files).
[[nodiscard]] std::filesystem::path namedBy(const std::string& file, const std::string& name);

}  // namespace pto::io
