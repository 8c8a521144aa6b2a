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

}  // namespace pto::io
