#pragma once
// One writer per sweep folder. A sweep (and `gdsweep maps`, which rewrites store.h5) holds an
// exclusive flock(2) on DIR/.gdsweep.lock for its lifetime; a second one is refused with a
// message naming the holder (PID, host, start time, command), which the file records. The kernel
// releases the lock when the holder dies, so a crashed or killed sweep never keeps it: the next
// one takes it over and only the stale text in the file is left to overwrite. A lock that is
// busy is tried again for up to a second, so that a reader's brief look (`status`) never makes a
// starting sweep fail.
#include <stdexcept>
#include <string>

#include "engine/common/exit_codes.hpp"

namespace gds::sweep {

using gds::kExitBusy;  // engine/common/exit_codes.hpp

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
  // Whether another process holds the lock of `dir` now (a live sweep), without taking it.
  static bool held_by_another(const std::string& dir);

  // The record this holder wrote stays after it ends (a sweep or maps that did its work); else
  // the previous record is put back, so that a refused command changes nothing in the folder.
  void keep_record() { keep_ = true; }

 private:
  int fd_ = -1;
  bool keep_ = false;
  std::string previous_;  // the record before this holder's
};

}  // namespace gds::sweep
