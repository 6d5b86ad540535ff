#pragma once
// A small RAII wrapper over the HDF5 C API: files, groups, 1-D/2-D double and int datasets,
// scalar datasets with a `unit` attribute (H5MD style), and string/number attributes.
// Not thread-safe (neither is the library): one thread writes.
#include <hdf5.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gds::h5 {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) { reset(); id_ = o.id_; closer_ = o.closer_; o.id_ = -1; }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }
  hid_t id() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }
  void reset() { if (id_ >= 0 && closer_) closer_(id_); id_ = -1; }

 private:
  hid_t id_ = -1;
  herr_t (*closer_)(hid_t) = nullptr;
};

class Group {
 public:
  Group() = default;
  explicit Group(Handle h) : h_(std::move(h)) {}
  hid_t id() const { return h_.id(); }

  Group create_group(const std::string& name) const;
  Group open_group(const std::string& name) const;
  Group require_group(const std::string& name) const;  // open or create
  bool exists(const std::string& name) const;

  void write(const std::string& name, const std::vector<double>& v, const std::string& unit = "") const;
  void write(const std::string& name, const std::vector<std::int64_t>& v, const std::string& unit = "") const;
  void write_matrix(const std::string& name, const double* data, std::size_t rows, std::size_t cols, const std::string& unit = "") const;
  void write_scalar(const std::string& name, double value, const std::string& unit = "") const;
  void write_string(const std::string& name, const std::string& value) const;
  // 1-D array of fixed-length, null-padded strings (the longest sets the length).
  void write_strings(const std::string& name, const std::vector<std::string>& v) const;

  std::vector<double> read_doubles(const std::string& name) const;
  std::vector<std::int64_t> read_ints(const std::string& name) const;
  std::vector<double> read_matrix(const std::string& name, std::size_t& rows, std::size_t& cols) const;
  double read_scalar(const std::string& name) const;
  std::string read_string(const std::string& name) const;
  // 1-D array of strings, fixed-length (null-padded or -terminated) or variable-length.
  std::vector<std::string> read_strings(const std::string& name) const;

  void attr(const std::string& name, const std::string& value) const;
  void attr(const std::string& name, double value) const;
  void attr(const std::string& name, std::int64_t value) const;
  std::string attr_string(const std::string& name) const;
  double attr_double(const std::string& name) const;
  std::int64_t attr_int(const std::string& name) const;
  bool has_attr(const std::string& name) const;

 private:
  Handle h_;
};

class File {
 public:
  // in_memory: the file is built in memory (HDF5's core driver) and reaches `path` only through
  // save(). HDF5 1.10 does not report every failed write to disk (a full disk can leave
  // zero-filled holes behind a successful H5Fclose); writing the image ourselves checks each byte.
  // edit_in_memory: an existing file loaded into memory, changed there; the file on disk is
  // untouched until its image is saved (save_as a temporary, then renamed: replace_file).
  enum class Mode { read, read_write, truncate, in_memory, edit_in_memory };
  File(const std::string& path, Mode mode);
  Group root() const;
  hid_t id() const { return h_.id(); }
  void flush() const;
  // in_memory: writes the file to its path and fsyncs it; throws IoError (engine/atomic_file.hpp).
  void save() const;
  void save_as(const std::string& path) const;

 private:
  Handle h_;
  std::string path_;
};

// Writes the image of an open file to `path` and fsyncs it (File::save; the sweep's store).
void save_image(hid_t file, const std::string& path);

// Silence the library's own error printing (we report errors ourselves).
void quiet_errors();

}  // namespace gds::h5
