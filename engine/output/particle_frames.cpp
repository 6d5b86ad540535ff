#include "engine/output/particle_frames.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <sstream>

#include "engine/output/atomic_file.hpp"
#include "engine/common/number_text.hpp"

namespace gds {

static_assert(std::endian::native == std::endian::little, "the VTK files say byte_order=\"LittleEndian\"");

ParticleSchedule::ParticleSchedule(const Scene& scene, double dt) : mode_(scene.record.particles.mode) {
  const auto& p = scene.record.particles;
  every_ = std::max(1, p.every_steps);
  first_ = static_cast<long long>(std::ceil(p.start_s / dt - 1e-9));
  spp_ = steps_per_period(scene);
  phase_frac_ = p.phase_rad / (2.0 * std::numbers::pi);
  if (mode_ == ParticleFrames::phase && spp_ > 0) {
    // dt aligned to the period: frame j of every period on the step nearest its phase
    for (int j = 0; j < p.per_period; ++j)
      offsets_.push_back(std::llround((phase_frac_ + static_cast<double>(j) / p.per_period) * static_cast<double>(spp_)) % spp_);
    std::sort(offsets_.begin(), offsets_.end());
    offsets_.erase(std::unique(offsets_.begin(), offsets_.end()), offsets_.end());
  }
  per_T_ = p.per_period * scene.drive.frequency_Hz * dt;
  phase_frames_ = phase_frac_ * p.per_period;
}

bool ParticleSchedule::due(long long n) const {
  if (mode_ == ParticleFrames::off || n < first_) return false;
  if (mode_ == ParticleFrames::steps) return n % every_ == 0;
  if (spp_ > 0) return std::binary_search(offsets_.begin(), offsets_.end(), n % spp_);
  // dt not aligned: the first step at or after each frame time (k + phase / 2 pi + j / per_period) T,
  // as the stroboscopic samples: frame positions s = (t / T - phase / 2 pi) per_period
  auto frame_position = [&](long long k) { return std::floor(static_cast<double>(k) * per_T_ - phase_frames_ + 1e-9); };
  return frame_position(n) > frame_position(n - 1);
}

namespace {

// ---- VTK XML pieces ---------------------------------------------------------------------------

constexpr char kB64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// format="binary": the byte count as UInt64, then the bytes, base64-encoded as one stream.
std::string base64_block(const void* data, std::size_t bytes) {
  std::string raw(sizeof(std::uint64_t) + bytes, '\0');
  const std::uint64_t n = bytes;
  std::memcpy(raw.data(), &n, sizeof n);
  if (bytes) std::memcpy(raw.data() + sizeof n, data, bytes);
  std::string out;
  out.reserve((raw.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= raw.size(); i += 3) {
    const auto a = static_cast<unsigned char>(raw[i]), b = static_cast<unsigned char>(raw[i + 1]), c = static_cast<unsigned char>(raw[i + 2]);
    out += kB64[a >> 2];
    out += kB64[((a & 3) << 4) | (b >> 4)];
    out += kB64[((b & 15) << 2) | (c >> 6)];
    out += kB64[c & 63];
  }
  if (const std::size_t left = raw.size() - i; left > 0) {
    const auto a = static_cast<unsigned char>(raw[i]);
    const auto b = left > 1 ? static_cast<unsigned char>(raw[i + 1]) : 0;
    out += kB64[a >> 2];
    out += kB64[((a & 3) << 4) | (b >> 4)];
    out += left > 1 ? kB64[(b & 15) << 2] : '=';
    out += '=';
  }
  return out;
}

template <typename T>
const char* vtk_type() {
  if constexpr (std::is_same_v<T, double>) return "Float64";
  else if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
  else return "Int32";
}

template <typename T>
void data_array(std::ostringstream& os, const char* name, int components, const std::vector<T>& v) {
  os << "        <DataArray type=\"" << vtk_type<T>() << "\" Name=\"" << name << "\"";
  if (components > 1) os << " NumberOfComponents=\"" << components << "\"";
  os << " format=\"binary\">\n          " << base64_block(v.data(), v.size() * sizeof(T)) << "\n        </DataArray>\n";
}

std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

template <typename T>
void field_value(std::ostringstream& os, const char* name, T v) {
  os << "      <DataArray type=\"" << vtk_type<T>() << "\" Name=\"" << name << "\" NumberOfTuples=\"1\" format=\"ascii\">";
  if constexpr (std::is_same_v<T, double>) os << exact(v);
  else os << v;
  os << "</DataArray>\n";
}

const char* kHeader = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n";
const char* kFooter = "  </PolyData>\n</VTKFile>\n";

// ---- the cavity's surfaces as polygons ----------------------------------------------------------

// each surface kind's polygons (engine/surfaces/surfaces.hpp), in the order of Surfaces
SurfaceMesh cavity_mesh(const CavityGeometry& g, double z0) {
  SurfaceMesh m;
  Surfaces::for_each([&](auto kind) { decltype(kind)::polygons(g, z0, m); });
  return m;
}

}  // namespace

std::string grains_vtp(const System& sys) {
  const GrainState& g = sys.grains();
  const auto n = static_cast<std::size_t>(g.size());
  const double r = sys.material().radius_m;
  std::vector<double> x(3 * n), v(3 * n), w(3 * n), speed(n), radius(n, r);
  std::vector<std::int32_t> id(n), conn(n), off(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    for (int c = 0; c < 3; ++c) {
      x[3 * i + c] = g.x(k, c);
      v[3 * i + c] = g.v(k, c);
      w[3 * i + c] = g.w(k, c);
    }
    speed[i] = std::sqrt(g.v(k, 0) * g.v(k, 0) + g.v(k, 1) * g.v(k, 1) + g.v(k, 2) * g.v(k, 2));
    id[i] = static_cast<std::int32_t>(i);
    conn[i] = static_cast<std::int32_t>(i);
    off[i] = static_cast<std::int32_t>(i + 1);
  }
  std::ostringstream os;
  os << kHeader << "    <FieldData>\n";
  field_value(os, "TimeValue", sys.time());
  field_value(os, "step", static_cast<std::int64_t>(sys.step_index()));
  field_value(os, "cavity_z", sys.cavity().z);
  field_value(os, "cavity_zdot", sys.cavity().zdot);
  os << "    </FieldData>\n    <Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n
     << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  data_array(os, "radius", 1, radius);
  data_array(os, "velocity", 3, v);
  data_array(os, "speed", 1, speed);
  data_array(os, "angular_velocity", 3, w);
  data_array(os, "id", 1, id);
  os << "      </PointData>\n      <Points>\n";
  data_array(os, "position", 3, x);
  os << "      </Points>\n      <Verts>\n";
  data_array(os, "connectivity", 1, conn);
  data_array(os, "offsets", 1, off);
  os << "      </Verts>\n    </Piece>\n" << kFooter;
  return os.str();
}

std::string walls_vtp(const CavityGeometry& geo, double z, double t) {
  const SurfaceMesh m = cavity_mesh(geo, z);
  std::ostringstream os;
  os << kHeader << "    <FieldData>\n";
  field_value(os, "TimeValue", t);
  field_value(os, "cavity_z", z);
  os << "    </FieldData>\n    <Piece NumberOfPoints=\"" << m.xyz.size() / 3
     << "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" << m.offsets.size()
     << "\">\n      <CellData Scalars=\"surface\">\n";
  data_array(os, "surface", 1, m.surface);
  os << "      </CellData>\n      <Points>\n";
  data_array(os, "position", 3, m.xyz);
  os << "      </Points>\n      <Polys>\n";
  data_array(os, "connectivity", 1, m.connectivity);
  data_array(os, "offsets", 1, m.offsets);
  os << "      </Polys>\n    </Piece>\n" << kFooter;
  return os.str();
}

std::string frame_file_name(const std::string& prefix, std::size_t k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "_%06zu.vtp", k);
  return prefix + buf;
}

std::string pvd_text(const std::vector<ParticleFrame>& frames, const std::string& prefix) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n";
  for (std::size_t k = 0; k < frames.size(); ++k)
    os << "    <DataSet timestep=\"" << exact(frames[k].t) << "\" group=\"\" part=\"0\" file=\"" << frame_file_name(prefix, k) << "\"/>\n";
  os << "  </Collection>\n</VTKFile>\n";
  return os.str();
}

// ---- the writer ---------------------------------------------------------------------------------

namespace {
constexpr const char* kPrefixes[] = {"grains", "walls"};
}

ParticleWriter::ParticleWriter(const Scene& scene, double dt, std::string dir) : schedule_(scene, dt), dir_(std::move(dir)) {}

void ParticleWriter::remove_series_from(std::size_t first_frame) const {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir_, ec)) return;
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const std::string name = e.path().filename().string();
    for (const std::string prefix : kPrefixes) {
      // PREFIX_NNNNNN.vtp (and its temporaries): only this writer's own names are touched
      if (name.rfind(prefix + "_", 0) != 0) continue;
      const std::size_t digits_end = name.find_first_not_of("0123456789", prefix.size() + 1);
      if (digits_end == prefix.size() + 1 || digits_end == std::string::npos || name.compare(digits_end, 4, ".vtp") != 0) continue;
      const bool temporary = name.size() > digits_end + 4;
      if (temporary && name.compare(digits_end + 4, 5, ".tmp.") != 0) continue;
      const std::string digits = name.substr(prefix.size() + 1, digits_end - prefix.size() - 1);
      if (temporary || digits.size() > 18 || std::stoull(digits) >= first_frame) fs::remove(e.path(), ec);
    }
    for (const std::string prefix : kPrefixes)
      if (name.rfind(prefix + ".pvd.tmp.", 0) == 0) fs::remove(e.path(), ec);
  }
}

void ParticleWriter::start() {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (!std::filesystem::is_directory(dir_)) throw IoError(dir_, "cannot create the folder for the grain frames: " + ec.message());
  frames_.clear();
  remove_series_from(0);
  listed_ = static_cast<std::size_t>(-1);
  flush();
}

void ParticleWriter::resume(std::vector<ParticleFrame> frames) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  frames_ = std::move(frames);
  // Frames the checkpoint lists but the folder lacks (deleted by hand) cannot be made again: the
  // series goes on after the last one present, so that no .pvd names a missing file.
  for (std::size_t k = 0; k < frames_.size(); ++k) {
    if (std::filesystem::exists(dir_ + "/" + frame_file_name("grains", k), ec) && std::filesystem::exists(dir_ + "/" + frame_file_name("walls", k), ec))
      continue;
    std::cerr << "gdsweep: note: grain frames " << k << ".." << frames_.size() - 1 << " of the checkpoint are missing in " << dir_
              << "; the series goes on from frame " << k << " with the frames still to come\n";
    frames_.resize(k);
    break;
  }
  remove_series_from(frames_.size());
  listed_ = static_cast<std::size_t>(-1);
  flush();
}

void ParticleWriter::after_step(const System& sys) {
  if (!schedule_.due(sys.step_index())) return;
  const std::size_t k = frames_.size();
  replace_file(dir_ + "/" + frame_file_name("grains", k), grains_vtp(sys));
  replace_file(dir_ + "/" + frame_file_name("walls", k), walls_vtp(sys.geometry(), sys.cavity().z, sys.time()));
  frames_.push_back({sys.step_index(), sys.time()});
  // The .pvd files grow with the run: rewritten at most every 2 s of wall time (a viewer of a
  // running run sees it advance; a long series is not rewritten at every frame), at every
  // checkpoint and at the end (flush).
  if (std::chrono::steady_clock::now() - last_flush_ >= std::chrono::seconds(2)) flush();
}

void ParticleWriter::flush() {
  if (listed_ == frames_.size()) return;
  for (const std::string prefix : kPrefixes) replace_file(dir_ + "/" + prefix + ".pvd", pvd_text(frames_, prefix));
  listed_ = frames_.size();
  last_flush_ = std::chrono::steady_clock::now();
}

}  // namespace gds
