#include "engine/output/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace gds {

void write_synced(const std::string& path, const void* data, std::size_t size) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw IoError(path, std::strerror(errno));
  const char* p = static_cast<const char*>(data);
  for (std::size_t left = size; left > 0;) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : EIO;
      ::close(fd);
      throw IoError(path, std::strerror(e));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  // fsync: some file systems (NFS, quotas) report a failed write only here, and without it a
  // crash of the machine could leave the renamed file empty
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    throw IoError(path, std::strerror(e));
  }
  if (::close(fd) != 0) throw IoError(path, std::strerror(errno));
}

void replace_file(const std::string& path, const std::function<void(const std::string& tmp)>& write) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    write(tmp);
  } catch (const IoError& e) {
    std::remove(tmp.c_str());
    if (e.file() == tmp) throw IoError(path, e.reason());  // the user knows the file by its real name
    throw;
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw IoError(path, "cannot rename " + tmp + " over it: " + std::strerror(e));
  }
}

void replace_file(const std::string& path, const std::string& text) {
  replace_file(path, [&](const std::string& tmp) { write_synced(tmp, text.data(), text.size()); });
}

}  // namespace gds
