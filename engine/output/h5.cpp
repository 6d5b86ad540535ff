#include "engine/output/h5.hpp"

#include <hdf5_hl.h>

#include <algorithm>
#include <cstdio>

#include "engine/output/atomic_file.hpp"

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

Handle scalar_space() { return Handle(check(H5Screate(H5S_SCALAR), "dataspace"), H5Sclose); }

Handle dataspace(std::vector<hsize_t> dims) {
  return Handle(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "dataspace"), H5Sclose);
}

// Creation properties of a group (H5P_GROUP_CREATE), dataset or file: with or without times.
Handle creation_props(hid_t cls, const Options& opt) {
  Handle p(check(H5Pcreate(cls), "property list"), H5Pclose);
  check_status(H5Pset_obj_track_times(p.id(), opt.track_times), "track times");
  return p;
}

void write_attr(hid_t loc, const std::string& name, hid_t type, const void* value, const Handle& sp = scalar_space()) {
  if (H5Aexists(loc, name.c_str()) > 0) H5Adelete(loc, name.c_str());
  Handle at(check(H5Acreate2(loc, name.c_str(), type, sp.id(), H5P_DEFAULT, H5P_DEFAULT), "attribute " + name), H5Aclose);
  check_status(H5Awrite(at.id(), type, value), "write attribute " + name);
}

void write_string_attr(hid_t loc, const std::string& name, const std::string& value, const Options& opt) {
  Handle t = string_type(value.size() + (opt.nul_terminated_attrs ? 1 : 0));
  write_attr(loc, name, t.id(), value.c_str());
}

Handle open_attr(hid_t loc, const std::string& name) {
  return Handle(check(H5Aopen(loc, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
}

Dataset write_dataset(hid_t loc, const std::string& name, hid_t type, const void* data, const Handle& space, const std::string& unit,
                      const Options& opt) {
  Handle dcpl = creation_props(H5P_DATASET_CREATE, opt);
  Dataset ds(Handle(check(H5Dcreate2(loc, name.c_str(), type, space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT), "create dataset " + name), H5Dclose),
             opt);
  if (data) check_status(H5Dwrite(ds.id(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
  if (!unit.empty()) {
    ds.attr("unit", unit);  // H5MD style: every quantity carries its SI unit
    ds.attr("units", cf_units(unit));  // and CF's spelling of it
  }
  return ds;
}

// A link to an object of this file (not an external link into another one).
bool hard_link(hid_t loc, const std::string& name) {
  H5L_info_t info;
  return H5Lget_info(loc, name.c_str(), &info, H5P_DEFAULT) >= 0 && info.type == H5L_TYPE_HARD;
}

// The last part of an object's path.
std::string own_name(hid_t obj) {
  const ssize_t n = H5Iget_name(obj, nullptr, 0);
  if (n <= 0) throw Error("HDF5: object without a name");
  std::string path(static_cast<std::size_t>(n) + 1, '\0');
  H5Iget_name(obj, path.data(), path.size());
  path.resize(static_cast<std::size_t>(n));
  return path.substr(path.rfind('/') + 1);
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

// Attributes and datasets are read alike but through different calls.
herr_t read_into(hid_t obj, bool is_attr, hid_t mem_type, void* buf) {
  return is_attr ? H5Aread(obj, mem_type, buf) : H5Dread(obj, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
}

// A fixed-length string attribute or scalar dataset, trailing NULs dropped.
std::string read_text(hid_t obj, bool is_attr, const std::string& what) {
  Handle ft(is_attr ? H5Aget_type(obj) : H5Dget_type(obj), H5Tclose);
  const std::size_t len = H5Tget_size(ft.id());
  std::string s(len, '\0');
  Handle mt = string_type(len);
  check_status(read_into(obj, is_attr, mt.id(), s.data()), "read " + what);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

// Type class, shape and contents of an attribute or a dataset (Value).
Value read_value(hid_t obj, bool is_attr) {
  Value v;
  Handle ft(is_attr ? H5Aget_type(obj) : H5Dget_type(obj), H5Tclose);
  Handle sp(is_attr ? H5Aget_space(obj) : H5Dget_space(obj), H5Sclose);
  v.type_class = H5Tget_class(ft.id());
  const int nd = H5Sget_simple_extent_ndims(sp.id());
  v.dims.resize(static_cast<std::size_t>(std::max(nd, 0)));
  if (nd > 0) H5Sget_simple_extent_dims(sp.id(), v.dims.data(), nullptr);
  const auto count = static_cast<std::size_t>(std::max<hssize_t>(H5Sget_simple_extent_npoints(sp.id()), 0));
  const auto read = [&](hid_t mt, void* buf) { return read_into(obj, is_attr, mt, buf) >= 0; };
  if (v.type_class == H5T_VLEN || v.type_class == H5T_REFERENCE || v.type_class == H5T_COMPOUND) return v;
  if (v.type_class == H5T_STRING && H5Tis_variable_str(ft.id()) > 0) {
    std::vector<char*> buf(count, nullptr);
    Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt.id(), H5T_VARIABLE);
    if (read(mt.id(), buf.data())) {
      for (char* c : buf) v.texts.emplace_back(c ? c : "");
      H5Dvlen_reclaim(mt.id(), sp.id(), H5P_DEFAULT, buf.data());
    }
    return v;
  }
  Handle mt(H5Tget_native_type(ft.id(), H5T_DIR_ASCEND), H5Tclose);
  v.bytes.resize(count * H5Tget_size(mt.id()));
  if (!v.bytes.empty() && !read(mt.id(), v.bytes.data())) v.bytes.clear();
  return v;
}

template <class Sink>
herr_t collect_name(hid_t, const char* name, const Sink*, void* out) {
  static_cast<std::vector<std::string>*>(out)->push_back(name);
  return 0;
}

void save_image(hid_t file, const std::string& path) {
  check_status(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush " + path);
  const ssize_t n = H5Fget_file_image(file, nullptr, 0);
  if (n < 0) throw Error("HDF5: image of " + path);
  std::vector<char> image(static_cast<std::size_t>(n));
  if (H5Fget_file_image(file, image.data(), image.size()) != n) throw Error("HDF5: image of " + path);
  write_synced(path, image.data(), image.size());
}

}  // namespace

void quiet_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::string cf_units(const std::string& unit) {
  if (unit == "period" || unit == "period-1" || unit == "bool") return "1";
  // a square: "(N)2" -> "N2"; "(m s-1)2" stays as it is (UDUNITS reads it)
  if (unit.size() > 3 && unit.front() == '(' && unit.compare(unit.size() - 2, 2, ")2") == 0) {
    const std::string base = unit.substr(1, unit.size() - 3);
    if (base == "1") return "1";
    if (base.find(' ') == std::string::npos) return base + "2";
  }
  return unit;
}

// ---- File -----------------------------------------------------------------------------------

File::File(const std::string& path, Mode mode, Options opt) : path_(path), opt_(opt) {
  quiet_errors();
  hid_t id = -1;
  const bool creates = mode == Mode::truncate || mode == Mode::in_memory;
  Handle fcpl = creation_props(H5P_FILE_CREATE, opt);  // the root group's times
  if (mode == Mode::truncate) {
    id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.id(), H5P_DEFAULT);
  } else if (mode == Mode::in_memory) {
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    H5Pset_fapl_core(fapl.id(), 1 << 20, 0);  // grows by 1 MiB, no backing store
    id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.id(), fapl.id());
  } else if (mode == Mode::edit_in_memory) {
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    H5Pset_fapl_core(fapl.id(), 1 << 20, 0);  // the file's image in memory, changes not written back
    id = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.id());
  } else {
    id = H5Fopen(path.c_str(), mode == Mode::read ? H5F_ACC_RDONLY : H5F_ACC_RDWR, H5P_DEFAULT);
  }
  if (id < 0) throw Error("cannot " + std::string(creates ? "create" : "open") + " HDF5 file " + path);
  h_ = Handle(id, H5Fclose);
}

Group File::root() const {
  return Group(Handle(check(H5Gopen2(h_.id(), "/", H5P_DEFAULT), "open /"), H5Gclose), opt_);
}

void File::flush() const { check_status(H5Fflush(h_.id(), H5F_SCOPE_GLOBAL), "flush"); }

namespace {
// A file whose root declares its conventions (a run file, the store) is read as netCDF-4: every
// axis needs a dimension. Checkpoints and settled packings are ours alone and stay as they are.
void complete_if_netcdf(const Group& root) {
  if (root.has_attr("Conventions")) root.complete_dimensions();
}
}  // namespace

void File::save() const {
  complete_if_netcdf(root());
  save_image(h_.id(), path_);
}
void File::save_as(const std::string& path) const {
  complete_if_netcdf(root());
  save_image(h_.id(), path);
}

// ---- Object: attributes ---------------------------------------------------------------------

Kind Object::kind() const {
  switch (H5Iget_type(id())) {
    case H5I_GROUP: return Kind::group;
    case H5I_DATASET: return Kind::dataset;
    default: return Kind::other;
  }
}

void Object::attr(const std::string& name, const std::string& value) const { write_string_attr(id(), name, value, opt_); }
void Object::attr(const std::string& name, double value) const { write_attr(id(), name, H5T_NATIVE_DOUBLE, &value); }
void Object::attr(const std::string& name, std::int64_t value) const { write_attr(id(), name, H5T_NATIVE_INT64, &value); }
void Object::attr(const std::string& name, const std::vector<double>& values) const {
  write_attr(id(), name, H5T_NATIVE_DOUBLE, values.data(), dataspace({values.size()}));
}
bool Object::has_attr(const std::string& name) const { return H5Aexists(id(), name.c_str()) > 0; }

std::string Object::attr_string(const std::string& name) const { return read_text(open_attr(id(), name).id(), true, "attribute " + name); }
double Object::attr_double(const std::string& name) const {
  Handle at = open_attr(id(), name);
  double v = 0;
  check_status(H5Aread(at.id(), H5T_NATIVE_DOUBLE, &v), "read attribute " + name);
  return v;
}
std::int64_t Object::attr_int(const std::string& name) const {
  Handle at = open_attr(id(), name);
  std::int64_t v = 0;
  check_status(H5Aread(at.id(), H5T_NATIVE_INT64, &v), "read attribute " + name);
  return v;
}

std::vector<std::string> Object::attr_names() const {
  std::vector<std::string> names;
  hsize_t idx = 0;
  check_status(H5Aiterate2(id(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name<H5A_info_t>, &names), "list attributes");
  return names;
}

Value Object::attr_value(const std::string& name) const { return read_value(open_attr(id(), name).id(), true); }

// ---- Dataset --------------------------------------------------------------------------------

Dataset::Dataset(Object o) : Object(std::move(o)) {
  if (kind() != Kind::dataset) throw Error("HDF5: not a dataset");
}

Value Dataset::value() const { return read_value(id(), false); }

void Dataset::make_scale(const std::string& name) const { check_status(H5DSset_scale(id(), name.c_str()), "dimension scale " + name); }
void Dataset::attach_scale(const Dataset& scale, unsigned dim) const {
  check_status(H5DSattach_scale(id(), scale.id(), dim), "attach dimension scale");
}
void Dataset::label_dim(unsigned dim, const std::string& label) const {
  check_status(H5DSset_label(id(), dim, label.c_str()), "dimension label " + label);
}
bool Dataset::is_scale() const { return H5DSis_scale(id()) > 0; }
bool Dataset::has_scale(const Dataset& scale, unsigned dim) const { return H5DSis_attached(id(), scale.id(), dim) > 0; }
bool Dataset::has_any_scale(unsigned dim) const { return H5DSget_num_scales(id(), dim) > 0; }
bool Dataset::is_bare_dimension() const {
  return is_scale() && has_attr("NAME") && attr_string("NAME").rfind(kBareDimensionName, 0) == 0;
}

std::vector<hsize_t> Dataset::shape() const {
  Handle sp(H5Dget_space(id()), H5Sclose);
  const int nd = H5Sget_simple_extent_ndims(sp.id());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(nd, 0)));
  if (nd > 0) H5Sget_simple_extent_dims(sp.id(), dims.data(), nullptr);
  return dims;
}

// ---- Group: links -------------------------------------------------------------------------

Group::Group(Object o) : Object(std::move(o)) {
  if (kind() != Kind::group) throw Error("HDF5: not a group");
}

Group Group::create_group(const std::string& name) const {
  Handle gcpl = creation_props(H5P_GROUP_CREATE, opt_);
  return Group(Handle(check(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, gcpl.id(), H5P_DEFAULT), "create group " + name), H5Gclose), opt_);
}
Group Group::open_group(const std::string& name) const {
  return Group(Handle(check(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), "open group " + name), H5Gclose), opt_);
}
Group Group::require_group(const std::string& name) const { return exists(name) ? open_group(name) : create_group(name); }
bool Group::exists(const std::string& name) const { return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0; }
Dataset Group::dataset(const std::string& name) const { return Dataset(open_dataset(id(), name), opt_); }

Object Group::open(const std::string& name) const {
  return Object(Handle(check(H5Oopen(id(), name.c_str(), H5P_DEFAULT), "open " + name), H5Oclose), opt_);
}

std::vector<std::string> Group::link_names() const {
  std::vector<std::string> names;
  hsize_t idx = 0;
  check_status(H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name<H5L_info_t>, &names), "list links");
  return names;
}

void Group::external_link(const std::string& name, const std::string& file, const std::string& object) const {
  check_status(H5Lcreate_external(file.c_str(), object.c_str(), id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), "external link " + name);
}

void Group::remove(const std::string& name) const { check_status(H5Ldelete(id(), name.c_str(), H5P_DEFAULT), "remove " + name); }

// ---- Group: datasets ------------------------------------------------------------------------

Dataset Group::write(const std::string& name, const std::vector<double>& v, const std::string& unit) const {
  return write_dataset(id(), name, H5T_NATIVE_DOUBLE, v.empty() ? nullptr : v.data(), dataspace({v.size()}), unit, opt_);
}
Dataset Group::write(const std::string& name, const std::vector<std::int64_t>& v, const std::string& unit) const {
  return write_dataset(id(), name, H5T_NATIVE_INT64, v.empty() ? nullptr : v.data(), dataspace({v.size()}), unit, opt_);
}
Dataset Group::write_matrix(const std::string& name, const double* data, std::size_t rows, std::size_t cols, const std::string& unit) const {
  return write_dataset(id(), name, H5T_NATIVE_DOUBLE, rows * cols != 0 ? data : nullptr, dataspace({rows, cols}), unit, opt_);
}
Dataset Group::write_matrix(const std::string& name, const std::int64_t* data, std::size_t rows, std::size_t cols, const std::string& unit) const {
  return write_dataset(id(), name, H5T_NATIVE_INT64, rows * cols != 0 ? data : nullptr, dataspace({rows, cols}), unit, opt_);
}
Dataset Group::write_scalar(const std::string& name, double value, const std::string& unit) const {
  return write_dataset(id(), name, H5T_NATIVE_DOUBLE, &value, scalar_space(), unit, opt_);
}
Dataset Group::write_string(const std::string& name, const std::string& value) const {
  Handle t = string_type(value.size());
  return write_dataset(id(), name, t.id(), value.c_str(), scalar_space(), "", opt_);
}

Dataset Group::write_strings(const std::string& name, const std::vector<std::string>& v, Strings layout) const {
  if (layout == Strings::variable) {
    std::vector<const char*> ptrs;
    for (const auto& e : v) ptrs.push_back(e.c_str());
    Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(t.id(), H5T_VARIABLE);
    return write_dataset(id(), name, t.id(), v.empty() ? nullptr : ptrs.data(), dataspace({v.size()}), "", opt_);
  }
  std::size_t len = 1;
  for (const auto& e : v) len = std::max(len, e.size());
  std::vector<char> buf(v.size() * len, '\0');
  for (std::size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), buf.begin() + static_cast<std::ptrdiff_t>(i * len));
  Handle t = string_type(len);
  H5Tset_strpad(t.id(), H5T_STR_NULLPAD);
  return write_dataset(id(), name, t.id(), v.empty() ? nullptr : buf.data(), dataspace({v.size()}), "", opt_);
}

// ---- Group: netCDF-4 dimensions --------------------------------------------------------------

void Group::dimension(const Dataset& scale, unsigned axis) const {
  if (!scale.is_scale()) scale.make_scale(own_name(scale.id()));
  const auto n = scale.shape();
  if (n.size() != 1) throw Error("HDF5: a dimension must be 1-D");
  for (const auto& name : link_names()) {
    if (!hard_link(id(), name)) continue;
    Object o = open(name);
    if (o.kind() != Kind::dataset) continue;
    const Dataset d(std::move(o));
    const auto s = d.shape();
    if (s.size() <= axis || s[axis] != n[0] || d.is_scale() || d.has_any_scale(axis)) continue;
    d.attach_scale(scale, axis);
  }
}

Dataset Group::bare_dimension(const std::string& name, std::size_t length) const {
  // no data written: no storage, a reader sees the fill value
  Dataset d = write_dataset(id(), name, H5T_NATIVE_INT, nullptr, dataspace({length}), "", opt_);
  char len[32];
  std::snprintf(len, sizeof len, "%10zu", length);  // netCDF-C's "%s%10d"
  d.make_scale(kBareDimensionName + std::string(len));
  return d;
}

void Group::complete_dimensions() const {
  for (const auto& name : link_names()) {
    if (!hard_link(id(), name)) continue;  // an external link is another file's
    Object o = open(name);
    if (o.kind() == Kind::group) {
      Group(std::move(o)).complete_dimensions();
      continue;
    }
    if (o.kind() != Kind::dataset) continue;
    const Dataset d(std::move(o));
    if (d.is_scale()) continue;  // its own dimension
    const auto s = d.shape();
    for (unsigned axis = 0; axis < s.size(); ++axis) {
      if (d.has_any_scale(axis)) continue;
      std::string dim = name + "_dim" + std::to_string(axis);
      while (exists(dim)) dim += "_";
      d.attach_scale(bare_dimension(dim, s[axis]), axis);
    }
  }
}

// ---- Group: reads ---------------------------------------------------------------------------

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
std::string Group::read_string(const std::string& name) const { return read_text(open_dataset(id(), name).id(), false, name); }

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

}  // namespace gds::h5
