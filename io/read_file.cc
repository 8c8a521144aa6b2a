#include "pto/io/read_file.h"

#include <fstream>
#include <sstream>
#include <system_error>

namespace pto::io {

std::optional<std::string> readWholeFile(const std::filesystem::path& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return text.str();
}

std::filesystem::path namedBy(const std::string& file, const std::string& name) {
  const std::filesystem::path named(name);
  return named.is_absolute() ? named : std::filesystem::path(file).parent_path() / named;
}

}  // namespace pto::io
