#include "sweeps/lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

namespace gds::sweep {

namespace {

std::string host_name() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "?";
  return buf;
}

std::string now_text() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S %Z", std::localtime(&t));
  return buf;
}

}  // namespace

std::string FolderLock::describe_holder(const std::string& dir) {
  std::ifstream in(path_in(dir));
  std::string line, all;
  while (std::getline(in, line)) all += (all.empty() ? "" : ", ") + line;
  return all;
}

bool FolderLock::held_by_another(const std::string& dir) {
  const int fd = ::open(path_in(dir).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;  // no lock file: no sweep has ever held it
  const bool busy = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // (releases the shared lock if it was taken)
  return busy;
}

FolderLock::FolderLock(const std::string& dir, const std::string& command) {
  const std::string path = path_in(dir);
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot create the lock file " + path + ": " + std::strerror(errno));
  int rc = 0, err = 0;
  for (int tries = 50;; ::usleep(20000)) {  // 50 x 20 ms: a reader's shared look at the lock ends long before
    if ((rc = ::flock(fd_, LOCK_EX | LOCK_NB)) == 0) break;
    err = errno;
    if (err != EWOULDBLOCK || --tries == 0) break;
  }
  if (rc != 0) {
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      const std::string who = describe_holder(dir);
      throw FolderBusy("\"" + dir + "\" is in use by another gdsweep process (" + (who.empty() ? "holder unknown" : who) +
                       "); wait for it to finish or stop it (Ctrl-C or kill PID) first. The lock (" + path +
                       ") is released when that process ends, even if it crashes.");
    }
    throw std::runtime_error("cannot lock " + path + ": " + std::strerror(err));
  }
  // Ours: replace the previous (dead) holder's record with this process's (kept for restoring).
  char buf[4096];
  for (ssize_t n; (n = ::pread(fd_, buf, sizeof buf, static_cast<off_t>(previous_.size()))) > 0;) previous_.append(buf, static_cast<std::size_t>(n));
  std::ostringstream rec;
  rec << "pid " << ::getpid() << " on " << host_name() << "\nsince " << now_text() << "\n" << command << "\n";
  const std::string text = rec.str();
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    // The lock is held; only its description could not be written (e.g. disk full): carry on.
  }
}

FolderLock::~FolderLock() {
  if (fd_ < 0) return;
  if (!keep_ && (::ftruncate(fd_, 0) != 0 ||
                 ::pwrite(fd_, previous_.data(), previous_.size(), 0) != static_cast<ssize_t>(previous_.size()))) {
    // only the description could not be put back: the lock itself is released below
  }
  ::close(fd_);  // closing the descriptor releases the flock; the file stays
}

}  // namespace gds::sweep
