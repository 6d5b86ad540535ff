#pragma once
// The project's one HDF5 layer: a small RAII wrapper over the C API. Files, groups, datasets
// (1-D/2-D double and int, scalars with an H5MD-style `unit` attribute, string arrays),
// attributes on groups and datasets, external links, dimension scales, and the type-blind reads
// the sweep store's digest walks the file with. Raw H5* calls belong here only.
// Not thread-safe (neither is the library): one thread writes.
//
// netCDF-4 / CF: what this layer writes is also a netCDF-4 file that xarray (h5netcdf), ncdump
// and other CF readers open without our code. The dataset writers add the CF `units` (cf_units)
// beside `unit`; netCDF-4 needs a dimension (an HDF5 dimension scale) on every axis of every
// dataset: the writers name the ones that mean something (Group::dimension, a coordinate such as
// t, or Group::bare_dimension, a dimension without values such as a run index), and saving a file
// whose root says `Conventions` (kConventions: the run files and the store; not the checkpoints)
// gives each axis still without one a dimension of its own (Group::complete_dimensions).
// The sweep store's digest leaves all of this out (sweeps/store.cpp): it is not results.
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

// How a file writes what it creates; groups and datasets inherit it from their file.
// The run files keep HDF5's defaults. The sweep store is rebuilt after every run and the same
// content must give the same bytes (no modification times), and its string attributes have always
// held a terminating NUL (one byte longer than the text): its layout is part of the format and the digest.
struct Options {
  bool track_times = true;           // modification times on groups and datasets
  bool nul_terminated_attrs = false;  // string attributes sized for a terminating NUL
};

enum class Kind { group, dataset, other };

inline constexpr const char* kConventions = "CF-1.10";  // the root attribute `Conventions`
// The NAME attribute of a netCDF-4 dimension that holds no values (netCDF-C's own marker; the
// dimension's length follows it).
inline constexpr const char* kBareDimensionName = "This is a netCDF dimension but not a netCDF variable.";
// The CF (UDUNITS) spelling of one of our units: the same text where it is one already ("m s-1",
// "N", "1"); "1" for counts of drive periods ("period", "period-1") and for "bool"; "(N)2" -> "N2".
std::string cf_units(const std::string& unit);

// A stored value read without knowing its type beforehand (the store's digest hashes them all).
struct Value {
  int type_class = H5T_NO_CLASS;     // H5T_class_t
  std::vector<hsize_t> dims;         // empty: a scalar
  std::vector<std::string> texts;    // variable-length strings
  std::vector<unsigned char> bytes;  // any other fixed-size type, in its native layout
  // Left empty: references, vlen sequences and compounds (the dimension scales' bookkeeping, in
  // memory as pointers), and contents that cannot be read (the type and shape still count).
};

// What groups and datasets share: an open object and its attributes.
class Object {
 public:
  Object() = default;
  explicit Object(Handle h, Options opt = {}) : h_(std::move(h)), opt_(opt) {}
  hid_t id() const { return h_.id(); }
  Kind kind() const;

  void attr(const std::string& name, const std::string& value) const;
  void attr(const std::string& name, double value) const;
  void attr(const std::string& name, std::int64_t value) const;
  void attr(const std::string& name, const std::vector<double>& values) const;  // a 1-D attribute
  std::string attr_string(const std::string& name) const;
  double attr_double(const std::string& name) const;
  std::int64_t attr_int(const std::string& name) const;
  bool has_attr(const std::string& name) const;
  std::vector<std::string> attr_names() const;  // in name order
  Value attr_value(const std::string& name) const;

 protected:
  Handle h_;
  Options opt_;
};

class Dataset : public Object {
 public:
  using Object::Object;
  explicit Dataset(Object o);  // throws unless o is a dataset
  Value value() const;
  std::vector<hsize_t> shape() const;  // empty: a scalar

  // Dimension scales (HDF5's high-level library).
  void make_scale(const std::string& name) const;
  void attach_scale(const Dataset& scale, unsigned dim) const;
  void label_dim(unsigned dim, const std::string& label) const;
  bool is_scale() const;
  bool has_scale(const Dataset& scale, unsigned dim) const;
  bool has_any_scale(unsigned dim) const;
  // A netCDF dimension that holds no values (Group::bare_dimension).
  bool is_bare_dimension() const;
};

// 1-D string arrays: fixed (null-padded, as wide as the longest) or variable-length (h5py's default for str).
enum class Strings { fixed, variable };

class Group : public Object {
 public:
  using Object::Object;
  explicit Group(Object o);  // throws unless o is a group

  Group create_group(const std::string& name) const;
  Group open_group(const std::string& name) const;
  Group require_group(const std::string& name) const;  // open or create
  bool exists(const std::string& name) const;
  Dataset dataset(const std::string& name) const;  // opens
  // Any object, following external links (throws if it cannot be reached).
  Object open(const std::string& name) const;
  std::vector<std::string> link_names() const;  // in name order
  void external_link(const std::string& name, const std::string& file, const std::string& object) const;
  void remove(const std::string& name) const;  // unlinks

  // The writers return the new dataset (for attributes beyond its unit).
  Dataset write(const std::string& name, const std::vector<double>& v, const std::string& unit = "") const;
  Dataset write(const std::string& name, const std::vector<std::int64_t>& v, const std::string& unit = "") const;
  // Row-major [rows][cols], always 2-D.
  Dataset write_matrix(const std::string& name, const double* data, std::size_t rows, std::size_t cols, const std::string& unit = "") const;
  Dataset write_matrix(const std::string& name, const std::int64_t* data, std::size_t rows, std::size_t cols, const std::string& unit = "") const;
  Dataset write_scalar(const std::string& name, double value, const std::string& unit = "") const;
  Dataset write_string(const std::string& name, const std::string& value) const;
  Dataset write_strings(const std::string& name, const std::vector<std::string>& v, Strings layout = Strings::fixed) const;

  std::vector<double> read_doubles(const std::string& name) const;
  std::vector<std::int64_t> read_ints(const std::string& name) const;
  std::vector<double> read_matrix(const std::string& name, std::size_t& rows, std::size_t& cols) const;
  double read_scalar(const std::string& name) const;
  std::string read_string(const std::string& name) const;
  // 1-D array of strings, fixed-length (null-padded or -terminated) or variable-length.
  std::vector<std::string> read_strings(const std::string& name) const;

  // netCDF-4 dimensions (see the top of this file).
  // `scale`, a 1-D dataset of this group or of a group above it, becomes a dimension of its own
  // name (if it is not one yet) and is attached to axis `axis` of every dataset of this group
  // that has the scale's length there and no dimension on that axis yet (a scale itself excepted).
  void dimension(const Dataset& scale, unsigned axis = 0) const;
  // A dimension without values (netCDF-C's own kind: a dataset named `name` whose NAME says it is
  // no variable, no data stored), for an axis that is an index only (run, pair, grain).
  Dataset bare_dimension(const std::string& name, std::size_t length) const;
  // Every axis of every dataset below this group (hard links only) that has no dimension yet gets
  // a bare one of its own, `<dataset>_dim<axis>` beside it (File::save and save_as).
  void complete_dimensions() const;
};

class File {
 public:
  // in_memory: the file is built in memory (HDF5's core driver) and reaches `path` only through
  // save(). HDF5 1.10 does not report every failed write to disk (a full disk can leave
  // zero-filled holes behind a successful H5Fclose); writing the image ourselves checks each byte.
  // edit_in_memory: an existing file loaded into memory, changed there; the file on disk is
  // untouched until its image is saved (save_as a temporary, then renamed: replace_file).
  enum class Mode { read, read_write, truncate, in_memory, edit_in_memory };
  // opt: how created groups and datasets are written (the creating modes also apply it to the root).
  File(const std::string& path, Mode mode, Options opt = {});
  Group root() const;
  hid_t id() const { return h_.id(); }
  void flush() const;
  // in_memory: writes the file to its path and fsyncs it; throws IoError (engine/output/atomic_file.hpp).
  // Both first give every axis without a dimension one (Group::complete_dimensions) if the root
  // has a `Conventions` attribute.
  void save() const;
  void save_as(const std::string& path) const;

 private:
  Handle h_;
  std::string path_;
  Options opt_;
};

// Silence the library's own error printing (we report errors ourselves).
void quiet_errors();

}  // namespace gds::h5
