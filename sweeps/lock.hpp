#pragma once
// One writer per sweep folder. A sweep (and `gdsweep maps`, which rewrites store.h5) holds an
// exclusive flock(2) on DIR/.gdsweep.lock for its lifetime; a second one is refused with a
// message naming the holder (PID, host, start time, command), which the file records. The kernel
// releases the lock when the holder dies, so a crashed or killed sweep never keeps it: the next
// one takes it over and only the stale text in the file is left to overwrite.
#include <stdexcept>
#include <string>

#include "engine/exit_codes.hpp"

namespace gds::sweep {

using gds::kExitBusy;  // engine/exit_codes.hpp

class FolderBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FolderLock {
 public:
  // Takes the lock of an existing folder `dir`; throws FolderBusy naming the holder, or
  // std::runtime_error when the lock file cannot be created.
  FolderLock(const std::string& dir, const std::string& command);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  static std::string path_in(const std::string& dir) { return dir + "/.gdsweep.lock"; }
  // The holder's record ("pid 123 on host, since ..., gdsweep sweep ..."), or "" if none.
  static std::string describe_holder(const std::string& dir);

 private:
  int fd_ = -1;
};

}  // namespace gds::sweep
