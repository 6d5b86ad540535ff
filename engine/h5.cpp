#include "engine/h5.hpp"

#include <algorithm>

#include "engine/atomic_file.hpp"

namespace gds::h5 {

namespace {

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw Error("HDF5: " + what);
  return id;
}
void check_status(herr_t st, const std::string& what) {
  if (st < 0) throw Error("HDF5: " + what);
}

Handle string_type(std::size_t len) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.id(), len ? len : 1);
  return t;
}

Handle dataspace(std::size_t rows, std::size_t cols = 0) {
  hsize_t dims[2] = {rows, cols};
  return Handle(check(H5Screate_simple(cols ? 2 : 1, dims, nullptr), "dataspace"), H5Sclose);
}

void write_dataset(hid_t loc, const std::string& name, hid_t type, const void* data, const Handle& space, const std::string& unit) {
  Handle ds(check(H5Dcreate2(loc, name.c_str(), type, space.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create dataset " + name), H5Dclose);
  if (data) check_status(H5Dwrite(ds.id(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
  if (!unit.empty()) {  // H5MD style: every quantity carries its SI unit
    Handle st = string_type(unit.size());
    Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
    Handle at(check(H5Acreate2(ds.id(), "unit", st.id(), sp.id(), H5P_DEFAULT, H5P_DEFAULT), "unit attribute"), H5Aclose);
    check_status(H5Awrite(at.id(), st.id(), unit.c_str()), "write unit");
  }
}

Handle open_dataset(hid_t loc, const std::string& name) {
  return Handle(check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name), H5Dclose);
}

std::size_t dataset_size(const Handle& ds, std::size_t* rows = nullptr, std::size_t* cols = nullptr) {
  Handle sp(H5Dget_space(ds.id()), H5Sclose);
  const int nd = H5Sget_simple_extent_ndims(sp.id());
  hsize_t dims[2] = {1, 1};
  if (nd > 2) throw Error("HDF5: dataset has more than two dimensions");
  if (nd > 0) H5Sget_simple_extent_dims(sp.id(), dims, nullptr);
  if (rows) *rows = nd > 0 ? dims[0] : 1;
  if (cols) *cols = nd > 1 ? dims[1] : 1;
  return nd == 0 ? 1 : static_cast<std::size_t>(dims[0] * (nd > 1 ? dims[1] : 1));
}

}  // namespace

void quiet_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

File::File(const std::string& path, Mode mode) : path_(path) {
  quiet_errors();
  hid_t id = -1;
  if (mode == Mode::truncate) {
    id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  } else if (mode == Mode::in_memory) {
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    H5Pset_fapl_core(fapl.id(), 1 << 20, 0);  // grows by 1 MiB, no backing store
    id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id());
  } else if (mode == Mode::edit_in_memory) {
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    H5Pset_fapl_core(fapl.id(), 1 << 20, 0);  // the file's image in memory, changes not written back
    id = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.id());
  } else {
    id = H5Fopen(path.c_str(), mode == Mode::read ? H5F_ACC_RDONLY : H5F_ACC_RDWR, H5P_DEFAULT);
  }
  if (id < 0) throw Error("cannot " + std::string(mode == Mode::read || mode == Mode::read_write || mode == Mode::edit_in_memory ? "open" : "create") + " HDF5 file " + path);
  h_ = Handle(id, H5Fclose);
}

Group File::root() const {
  return Group(Handle(check(H5Gopen2(h_.id(), "/", H5P_DEFAULT), "open /"), H5Gclose));
}

void File::flush() const { check_status(H5Fflush(h_.id(), H5F_SCOPE_GLOBAL), "flush"); }

void File::save() const { save_image(h_.id(), path_); }
void File::save_as(const std::string& path) const { save_image(h_.id(), path); }

void save_image(hid_t file, const std::string& path) {
  check_status(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush " + path);
  const ssize_t n = H5Fget_file_image(file, nullptr, 0);
  if (n < 0) throw Error("HDF5: image of " + path);
  std::vector<char> image(static_cast<std::size_t>(n));
  if (H5Fget_file_image(file, image.data(), image.size()) != n) throw Error("HDF5: image of " + path);
  write_synced(path, image.data(), image.size());
}

Group Group::create_group(const std::string& name) const {
  return Group(Handle(check(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name), H5Gclose));
}
Group Group::open_group(const std::string& name) const {
  return Group(Handle(check(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), "open group " + name), H5Gclose));
}
Group Group::require_group(const std::string& name) const { return exists(name) ? open_group(name) : create_group(name); }
bool Group::exists(const std::string& name) const { return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0; }

void Group::write(const std::string& name, const std::vector<double>& v, const std::string& unit) const {
  write_dataset(id(), name, H5T_NATIVE_DOUBLE, v.empty() ? nullptr : v.data(), dataspace(v.size()), unit);
}
void Group::write(const std::string& name, const std::vector<std::int64_t>& v, const std::string& unit) const {
  write_dataset(id(), name, H5T_NATIVE_INT64, v.empty() ? nullptr : v.data(), dataspace(v.size()), unit);
}
void Group::write_matrix(const std::string& name, const double* data, std::size_t rows, std::size_t cols, const std::string& unit) const {
  write_dataset(id(), name, H5T_NATIVE_DOUBLE, rows * cols != 0 ? data : nullptr, dataspace(rows, cols), unit);
}
void Group::write_scalar(const std::string& name, double value, const std::string& unit) const {
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  write_dataset(id(), name, H5T_NATIVE_DOUBLE, &value, sp, unit);
}
void Group::write_string(const std::string& name, const std::string& value) const {
  Handle t = string_type(value.size());
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  write_dataset(id(), name, t.id(), value.c_str(), sp, "");
}

void Group::write_strings(const std::string& name, const std::vector<std::string>& v) const {
  std::size_t len = 1;
  for (const auto& e : v) len = std::max(len, e.size());
  std::vector<char> buf(v.size() * len, '\0');
  for (std::size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), buf.begin() + static_cast<std::ptrdiff_t>(i * len));
  Handle t = string_type(len);
  H5Tset_strpad(t.id(), H5T_STR_NULLPAD);
  write_dataset(id(), name, t.id(), v.empty() ? nullptr : buf.data(), dataspace(v.size()), "");
}

std::vector<double> Group::read_doubles(const std::string& name) const {
  Handle ds = open_dataset(id(), name);
  std::vector<double> v(dataset_size(ds));
  if (!v.empty()) check_status(H5Dread(ds.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + name);
  return v;
}
std::vector<std::int64_t> Group::read_ints(const std::string& name) const {
  Handle ds = open_dataset(id(), name);
  std::vector<std::int64_t> v(dataset_size(ds));
  if (!v.empty()) check_status(H5Dread(ds.id(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + name);
  return v;
}
std::vector<double> Group::read_matrix(const std::string& name, std::size_t& rows, std::size_t& cols) const {
  Handle ds = open_dataset(id(), name);
  std::vector<double> v(dataset_size(ds, &rows, &cols));
  if (!v.empty()) check_status(H5Dread(ds.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + name);
  return v;
}
double Group::read_scalar(const std::string& name) const {
  const auto v = read_doubles(name);
  if (v.size() != 1) throw Error("HDF5: " + name + " is not a scalar");
  return v[0];
}
std::string Group::read_string(const std::string& name) const {
  Handle ds = open_dataset(id(), name);
  Handle ft(H5Dget_type(ds.id()), H5Tclose);
  const std::size_t len = H5Tget_size(ft.id());
  std::string s(len, '\0');
  Handle mt = string_type(len);
  check_status(H5Dread(ds.id(), mt.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data()), "read " + name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

namespace {
std::vector<std::string> read_vlen_strings(const Handle& ds, std::size_t n, const std::string& name) {
  std::vector<char*> buf(n, nullptr);
  Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mt.id(), H5T_VARIABLE);
  check_status(H5Dread(ds.id(), mt.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "read " + name);
  std::vector<std::string> out;
  for (char* c : buf) out.emplace_back(c ? c : "");
  Handle sp(H5Dget_space(ds.id()), H5Sclose);
  H5Dvlen_reclaim(mt.id(), sp.id(), H5P_DEFAULT, buf.data());
  return out;
}

std::vector<std::string> read_fixed_strings(const Handle& ds, std::size_t n, std::size_t len, const std::string& name) {
  std::vector<char> buf(n * len, '\0');
  // read as null-padded: a null-terminated memory type of the same size would cut the last
  // character of a string that fills its width ("ok" in a 2-byte null-padded dataset -> "o")
  Handle mt = string_type(len);
  H5Tset_strpad(mt.id(), H5T_STR_NULLPAD);
  check_status(H5Dread(ds.id(), mt.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "read " + name);
  std::vector<std::string> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::string s(buf.begin() + static_cast<std::ptrdiff_t>(i * len), buf.begin() + static_cast<std::ptrdiff_t>((i + 1) * len));
    while (!s.empty() && s.back() == '\0') s.pop_back();
    out[i] = std::move(s);
  }
  return out;
}
}  // namespace

std::vector<std::string> Group::read_strings(const std::string& name) const {
  Handle ds = open_dataset(id(), name);
  Handle ft(H5Dget_type(ds.id()), H5Tclose);
  if (H5Tget_class(ft.id()) != H5T_STRING) throw Error("HDF5: " + name + " is not an array of strings");
  const std::size_t n = dataset_size(ds);
  if (n == 0) return {};
  if (H5Tis_variable_str(ft.id()) > 0) return read_vlen_strings(ds, n, name);
  return read_fixed_strings(ds, n, H5Tget_size(ft.id()), name);
}

namespace {
void write_attr(hid_t loc, const std::string& name, hid_t type, const void* value) {
  if (H5Aexists(loc, name.c_str()) > 0) H5Adelete(loc, name.c_str());
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  Handle at(check(H5Acreate2(loc, name.c_str(), type, sp.id(), H5P_DEFAULT, H5P_DEFAULT), "attribute " + name), H5Aclose);
  check_status(H5Awrite(at.id(), type, value), "write attribute " + name);
}
Handle open_attr(hid_t loc, const std::string& name) {
  return Handle(check(H5Aopen(loc, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
}
}  // namespace

void Group::attr(const std::string& name, const std::string& value) const {
  Handle t = string_type(value.size());
  write_attr(id(), name, t.id(), value.c_str());
}
void Group::attr(const std::string& name, double value) const { write_attr(id(), name, H5T_NATIVE_DOUBLE, &value); }
void Group::attr(const std::string& name, std::int64_t value) const { write_attr(id(), name, H5T_NATIVE_INT64, &value); }
bool Group::has_attr(const std::string& name) const { return H5Aexists(id(), name.c_str()) > 0; }

std::string Group::attr_string(const std::string& name) const {
  Handle at = open_attr(id(), name);
  Handle ft(H5Aget_type(at.id()), H5Tclose);
  const std::size_t len = H5Tget_size(ft.id());
  std::string s(len, '\0');
  Handle mt = string_type(len);
  check_status(H5Aread(at.id(), mt.id(), s.data()), "read attribute " + name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}
double Group::attr_double(const std::string& name) const {
  Handle at = open_attr(id(), name);
  double v = 0;
  check_status(H5Aread(at.id(), H5T_NATIVE_DOUBLE, &v), "read attribute " + name);
  return v;
}
std::int64_t Group::attr_int(const std::string& name) const {
  Handle at = open_attr(id(), name);
  std::int64_t v = 0;
  check_status(H5Aread(at.id(), H5T_NATIVE_INT64, &v), "read attribute " + name);
  return v;
}

}  // namespace gds::h5
