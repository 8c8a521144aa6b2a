#include "pto/server/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

namespace pto::server {

int syncDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int result = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  return result;
}

std::optional<FileError> writeFileAtomically(const std::string& dir, const std::string& name,
                                             const std::string& bytes) {
  const std::string path = dir + "/" + name;
  std::string temp = dir + "/." + name + kTempMarker + "XXXXXX";
  const int fd = ::mkstemp(temp.data());
  if (fd < 0) return FileError{"cannot create a temporary file in", dir, errno};
  const auto fail = [&](const std::string& what, int error_number) {
    ::close(fd);
    ::unlink(temp.c_str());
    return FileError{what, temp, error_number};
  };
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("cannot write", errno);
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) return fail("cannot sync", errno);
  if (::close(fd) != 0) {
    const int error_number = errno;
    ::unlink(temp.c_str());
    return FileError{"cannot close", temp, error_number};
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int error_number = errno;
    ::unlink(temp.c_str());
    return FileError{"cannot rename a temporary file to", path, error_number};
  }
  if (const int e = syncDirectory(dir); e != 0) return FileError{"cannot sync", dir, e};
  return std::nullopt;
}

}  // namespace pto::server
