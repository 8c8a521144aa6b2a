#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pto::core {

/// Writes an 8-bit RGB image (`rgb`: width * height * 3 bytes, row 0 at the top) as a PNG file.
/// No compression (stored deflate blocks), so it needs no zlib: for pictures in tests and debugging.
/// Returns false when the file cannot be written.
[[nodiscard]] bool writePng(const std::string& path, int width, int height,
                            const std::vector<std::uint8_t>& rgb);

}  // namespace pto::core
