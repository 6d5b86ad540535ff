#include "engine/system/placement.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "engine/output/atomic_file.hpp"
#include "engine/contact/contact_law.hpp"
#include "engine/output/h5.hpp"
#include "engine/common/hash.hpp"
#include "engine/common/input_error.hpp"
#include "engine/common/rng.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/surfaces/surfaces.hpp"

namespace gds {

double settle_dt(const Scene& s) {
  if (s.settle.dt_s > 0) return s.settle.dt_s;
  // independent of the run's dt, so that one settled packing serves every dt of a study
  return std::min(contact_time(s, 1.0) / 20.0, 0.5 * stability_dt_bound(s, reference_impact_speed(s)));
}

// The scene settling actually integrates: the cavity held, the settle step, no drive.
Scene settle_scene(const Scene& s) {
  Scene k = s;
  k.drive = DriveConfig{};
  k.drive.mode = DriveMode::prescribed;
  k.drive.amplitude_m = 0;
  k.primary = PrimaryConfig{};
  k.time = TimeConfig{};
  k.time.dt_s = settle_dt(s);
  k.time.align_dt_to_period = false;
  k.record = RecordConfig{};
  k.stop = StopConfig{};
  k.checks = ChecksConfig{};
  k.neighbor = NeighborConfig{};  // list parameters do not change the physics
  if (s.settle.gamma_n > 0) k.contact.gamma_n = s.settle.gamma_n;
  k.name.clear();
  return k;
}

std::uint64_t settle_key(const Scene& s) {
  // Only what shapes the packing: drive, run length and recording do not.
  Scene k = settle_scene(s);
  k.record = RecordConfig{};
  k.stop = StopConfig{};
  k.twins = TwinsConfig{};
  k.name.clear();
  return fnv1a(scene_identity_text(k));
}

void place_grains(const Scene& s, const CavityGeometry& geo, SoA3& x) {
  const int n = s.particles.count;
  // a gap of 0.05r on each side, and a jitter of up to the gap per coordinate: grains never
  // overlap, and the packing is not left on a symmetric lattice
  const double r = s.particles.radius_m, gap = 0.05 * r, pitch = 2.0 * r + 2.0 * gap;
  const double lo = -geo.half_side_m + r + gap, hi = geo.half_side_m - r - gap;
  struct Site { double x, y, z; };
  std::vector<Site> sites;
  const int nxy = std::max(0, static_cast<int>(std::floor((hi - lo) / pitch)) + 1);
  for (double z = r + gap; z <= geo.ceiling_m - r - gap; z += pitch)
    for (int j = 0; j < nxy; ++j)
      for (int i = 0; i < nxy; ++i) {
        const Site p{lo + i * pitch, lo + j * pitch, z};
        // free: a sphere of radius r + gap at the site overlaps no surface (the box walls are
        // kept clear by the lattice's extent)
        if (placement_free(geo, p.x, p.y, p.z, r + gap)) sites.push_back(p);
      }
  if (static_cast<int>(sites.size()) < n)
    throw InputError("particles.count", std::to_string(n), "only " + std::to_string(sites.size()) + " grains can be placed without overlap in this cavity");
  // The lowest 1.5 n sites (a short fall), n of them drawn at random, each jittered within its gap.
  const std::size_t pool = std::min(sites.size(), static_cast<std::size_t>(std::ceil(1.5 * n)));
  Rng rng(s.seed, 0x706c616365ULL /* "place" */);
  for (std::size_t i = pool; i > 1; --i) std::swap(sites[i - 1], sites[rng.below(i)]);
  x.setZero(n, 3);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = sites[i].x + rng.uniform(-gap, gap);
    x(i, 1) = sites[i].y + rng.uniform(-gap, gap);
    x(i, 2) = sites[i].z + rng.uniform(-gap, gap);
  }
}

SettledState settle(const Scene& scene, bool progress) {
  SettledState st;
  st.key = settle_key(scene);
  const Scene sc = settle_scene(scene);
  System sys(sc);
  sys.set_motion(CavityMotion::held);
  sys.cavity() = CavityState{};
  place_grains(sc, sys.geometry(), sys.grains().x);
  sys.refresh();
  const int n = sys.grains().size();
  const double g = scene.gravity_m_per_s2;
  if (n > 0 && g > 0) {
    // At rest: mean kinetic energy per grain below the threshold, once the highest grain has had
    // time to fall to the floor.
    const double z_top = sys.grains().x.col(2).maxCoeff();
    const double min_time = 1.5 * std::sqrt(2.0 * z_top / g);
    const long long check = 2000;
    const long long max_steps = std::llround(scene.settle.max_time_s / sys.dt());
    double ke = 0;
    long long k = 0;
    for (; k < max_steps; ++k) {
      sys.step(false);
      if ((k + 1) % check != 0) continue;
      ke = sys.kinetic_energy_grains() / n;
      if (!std::isfinite(ke)) {
        st.failure = "settling went unstable (non-finite kinetic energy) at settle step " + std::to_string(k + 1) +
                     " with settle.dt = " + std::to_string(sys.dt()) + " s";
        st.hint = "set a smaller settle.dt (e.g. " + std::to_string(0.25 * sys.dt()) + " s)";
        return st;
      }
      if (progress) std::fprintf(stderr, "\rsettling: t = %.3f s, KE/grain = %.2e J   ", (k + 1) * sys.dt(), ke);
      if ((k + 1) * sys.dt() >= min_time && ke < scene.settle.kinetic_energy_per_grain_J) { ++k; break; }
    }
    if (progress) std::fprintf(stderr, "\n");
    if (ke >= scene.settle.kinetic_energy_per_grain_J) {
      std::ostringstream os;
      os << "the grains did not come to rest within settle.max_time = " << scene.settle.max_time_s
         << " s (KE/grain = " << ke << " J > settle.kinetic_energy_per_grain = " << scene.settle.kinetic_energy_per_grain_J << " J)";
      st.failure = os.str();
      st.hint = sc.contact.gamma_n == 0 && sc.contact.gamma_t == 0
                    ? "without contact damping the grains cannot come to rest: set settle.gamma_n (e.g. 3660) to settle with damping"
                    : "raise settle.max_time or settle.kinetic_energy_per_grain";
      st.settle_steps = max_steps;
      return st;
    }
    st.settle_steps = k;
    st.settle_time_s = k * sys.dt();
    st.final_ke_per_grain_J = ke;
  }
  st.x_rel = sys.grains().x;  // cavity at z = 0: lab frame = cavity frame
  st.v = sys.grains().v;
  st.w = sys.grains().w;
  return st;
}

void load_settled(System& sys, const SettledState& st) {
  auto& g = sys.grains();
  if (st.x_rel.rows() != g.size()) throw std::runtime_error("settled state has a different grain count");
  g.x = st.x_rel;
  g.x.col(2) += sys.cavity().z;
  g.v = st.v;
  g.w = st.w;
  g.v.col(2) += sys.cavity().zdot;
}

void save_settled(const SettledState& st, const std::string& path) {
  replace_file(path, [&](const std::string& tmp) {
    const h5::File f(tmp, h5::File::Mode::in_memory);
    auto g = f.root().create_group("settled");
    g.attr("key", static_cast<std::int64_t>(st.key));
    g.attr("settle_time_s", st.settle_time_s);
    g.attr("settle_steps", static_cast<std::int64_t>(st.settle_steps));
    g.attr("final_ke_per_grain_J", st.final_ke_per_grain_J);
    const auto rows = static_cast<std::size_t>(st.x_rel.rows());
    g.write_matrix("x_rel", soa_to_rows(st.x_rel).data(), rows, 3, "m");
    g.write_matrix("v", soa_to_rows(st.v).data(), rows, 3, "m s-1");
    g.write_matrix("w", soa_to_rows(st.w).data(), rows, 3, "rad s-1");
    f.save();
  });
}

SettledState read_settled(const std::string& path) {
  try {
    h5::File f(path, h5::File::Mode::read);
    auto g = f.root().open_group("settled");
    SettledState st;
    st.key = static_cast<std::uint64_t>(g.attr_int("key"));
    st.settle_time_s = g.attr_double("settle_time_s");
    st.settle_steps = g.attr_int("settle_steps");
    st.final_ke_per_grain_J = g.attr_double("final_ke_per_grain_J");
    auto read = [&](const char* name) {
      std::size_t rows = 0, cols = 0;
      const auto data = g.read_matrix(name, rows, cols);  // sets rows: read before from_rows
      if (rows > 0 && cols != 3) throw h5::Error(std::string(name) + ": expected 3 columns");
      return soa_from_rows(data, rows);
    };
    st.x_rel = read("x_rel");
    st.v = read("v");
    st.w = read("w");
    return st;
  } catch (const h5::Error& e) {
    throw InputError("settled state", "\"" + path + "\"", std::string("cannot be read: ") + e.what());
  }
}

}  // namespace gds
