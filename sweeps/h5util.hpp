#pragma once
// Small HDF5 C-API helpers for the sweep store: objects are created without modification
// times (H5Pset_obj_track_times off), so that the same content gives the same bytes.
// Not thread-safe: one writer thread.
#include <hdf5.h>

#include <string>
#include <vector>

namespace gds::sweep::h5u {

struct Obj {
  hid_t id = -1;
  Obj() = default;
  explicit Obj(hid_t i) : id(i) {}
  Obj(Obj&& o) noexcept : id(o.id) { o.id = -1; }
  Obj& operator=(Obj&& o) noexcept { std::swap(id, o.id); return *this; }
  Obj(const Obj&) = delete;
  ~Obj() { if (id >= 0) H5Oclose(id); }
};

// A new file, built in memory and written to `path` by save() (h5::File::Mode::in_memory: every
// write checked); closed on destruction.
class File {
 public:
  explicit File(const std::string& path);
  ~File();
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  hid_t root() const { return root_; }
  void save() const;  // throws IoError naming the file and the OS error

 private:
  hid_t file_ = -1, root_ = -1;
  std::string path_;
};

Obj group(hid_t parent, const std::string& name);
hid_t dataset_props();  // dcpl without time tracking (owned by the module)
void doubles(hid_t parent, const std::string& name, const std::vector<double>& v, const std::string& unit = "");
void matrix(hid_t parent, const std::string& name, const std::vector<double>& v, std::size_t rows, std::size_t cols, const std::string& unit = "");
void ints(hid_t parent, const std::string& name, const std::vector<long long>& v, const std::string& unit = "");
void int_matrix(hid_t parent, const std::string& name, const std::vector<long long>& v, std::size_t rows, std::size_t cols, const std::string& unit = "");
void strings(hid_t parent, const std::string& name, const std::vector<std::string>& v);
void attr(hid_t obj, const std::string& name, const std::string& value);
void attr(hid_t obj, const std::string& name, long long value);
void attr(hid_t obj, const std::string& name, double value);
void external_link(hid_t parent, const std::string& name, const std::string& file, const std::string& object);
Obj open(hid_t parent, const std::string& name);

}  // namespace gds::sweep::h5u
