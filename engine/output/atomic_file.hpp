#pragma once
// Files that are replaced whole (run files, checkpoints, settled packings, the sweep's store and
// text files): written to `PATH.tmp.<pid>` with every write and the fsync checked, then renamed
// over PATH. A kill leaves the old file or the new one (plus, perhaps, a `.tmp.<pid>` leftover
// that a sweep deletes at its next start); a full disk or any other write error leaves the old
// file as it was and raises IoError naming the file and the OS error.
#include <functional>
#include <stdexcept>
#include <string>

namespace gds {

class IoError : public std::runtime_error {
 public:
  IoError(const std::string& file, const std::string& reason)
      : std::runtime_error("cannot write " + file + ": " + reason), file_(file), reason_(reason) {}
  const std::string& file() const { return file_; }
  const std::string& reason() const { return reason_; }  // the OS error, e.g. "No space left on device"

 private:
  std::string file_, reason_;
};

// Writes `size` bytes to `path` (created or truncated) and fsyncs them.
void write_synced(const std::string& path, const void* data, std::size_t size);

// Replaces `path`: `write(tmp)` writes the temporary file (synced), which is then renamed over
// `path`. On any error the temporary file is deleted and `path` is left untouched.
void replace_file(const std::string& path, const std::function<void(const std::string& tmp)>& write);
void replace_file(const std::string& path, const std::string& text);

}  // namespace gds
