#include "sweeps/h5util.hpp"

#include <algorithm>
#include <cstring>

#include "engine/h5.hpp"

namespace gds::sweep::h5u {

namespace {

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw h5::Error("HDF5: " + what);
  return id;
}

hid_t group_props() {
  static const hid_t p = [] {
    const hid_t g = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_obj_track_times(g, 0);
    return g;
  }();
  return p;
}

void write(hid_t parent, const std::string& name, hid_t type, const void* data, const std::vector<hsize_t>& dims, const std::string& unit) {
  const hid_t sp = check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "dataspace " + name);
  const hid_t ds = H5Dcreate2(parent, name.c_str(), type, sp, H5P_DEFAULT, dataset_props(), H5P_DEFAULT);
  H5Sclose(sp);
  check(ds, "create dataset " + name);
  bool size0 = false;
  for (auto d : dims) size0 |= d == 0;
  const herr_t st = size0 ? 0 : H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  if (!unit.empty()) attr(ds, "unit", unit);
  H5Dclose(ds);
  if (st < 0) throw h5::Error("HDF5: write " + name);
}

}  // namespace

hid_t dataset_props() {
  static const hid_t p = [] {
    const hid_t d = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(d, 0);
    return d;
  }();
  return p;
}

File::File(const std::string& path) : path_(path) {
  h5::quiet_errors();
  const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_obj_track_times(fcpl, 0);  // the root group
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fapl_core(fapl, 1 << 20, 0);  // in memory until save()
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl);
  H5Pclose(fapl);
  H5Pclose(fcpl);
  check(file_, "create " + path);
  root_ = H5Gopen2(file_, "/", H5P_DEFAULT);
}

void File::save() const { h5::save_image(file_, path_); }

File::~File() {
  if (root_ >= 0) H5Gclose(root_);
  if (file_ >= 0) H5Fclose(file_);
}

Obj group(hid_t parent, const std::string& name) {
  return Obj(check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, group_props(), H5P_DEFAULT), "create group " + name));
}

Obj open(hid_t parent, const std::string& name) { return Obj(check(H5Oopen(parent, name.c_str(), H5P_DEFAULT), "open " + name)); }

void doubles(hid_t parent, const std::string& name, const std::vector<double>& v, const std::string& unit) {
  write(parent, name, H5T_NATIVE_DOUBLE, v.data(), {v.size()}, unit);
}

void matrix(hid_t parent, const std::string& name, const std::vector<double>& v, std::size_t rows, std::size_t cols, const std::string& unit) {
  write(parent, name, H5T_NATIVE_DOUBLE, v.data(), {rows, cols}, unit);
}

void ints(hid_t parent, const std::string& name, const std::vector<long long>& v, const std::string& unit) {
  write(parent, name, H5T_NATIVE_LLONG, v.data(), {v.size()}, unit);
}

void int_matrix(hid_t parent, const std::string& name, const std::vector<long long>& v, std::size_t rows, std::size_t cols, const std::string& unit) {
  write(parent, name, H5T_NATIVE_LLONG, v.data(), {rows, cols}, unit);
}

void strings(hid_t parent, const std::string& name, const std::vector<std::string>& v) {
  std::size_t len = 1;
  for (const auto& s : v) len = std::max(len, s.size());
  std::vector<char> buf(v.size() * len, '\0');
  for (std::size_t i = 0; i < v.size(); ++i) std::memcpy(buf.data() + i * len, v[i].data(), v[i].size());
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, len);
  H5Tset_strpad(t, H5T_STR_NULLPAD);
  try {
    write(parent, name, t, buf.data(), {v.size()}, "");
  } catch (...) {
    H5Tclose(t);
    throw;
  }
  H5Tclose(t);
}

void attr(hid_t obj, const std::string& name, const std::string& value) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, value.size() + 1);  // NUL-terminated, like the engine's attributes
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT);
  herr_t st = -1;
  if (a >= 0) {
    st = H5Awrite(a, t, value.c_str());
    H5Aclose(a);
  }
  H5Sclose(sp);
  H5Tclose(t);
  if (st < 0) throw h5::Error("HDF5: attribute " + name);
}

namespace {
void attr_num(hid_t obj, const std::string& name, hid_t type, const void* v) {
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name.c_str(), type, sp, H5P_DEFAULT, H5P_DEFAULT);
  herr_t st = -1;
  if (a >= 0) {
    st = H5Awrite(a, type, v);
    H5Aclose(a);
  }
  H5Sclose(sp);
  if (st < 0) throw h5::Error("HDF5: attribute " + name);
}
}  // namespace

void attr(hid_t obj, const std::string& name, long long value) { attr_num(obj, name, H5T_NATIVE_LLONG, &value); }
void attr(hid_t obj, const std::string& name, double value) { attr_num(obj, name, H5T_NATIVE_DOUBLE, &value); }

void external_link(hid_t parent, const std::string& name, const std::string& file, const std::string& object) {
  if (H5Lcreate_external(file.c_str(), object.c_str(), parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
    throw h5::Error("HDF5: external link " + name);
}

}  // namespace gds::sweep::h5u
