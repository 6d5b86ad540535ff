#pragma once
// Initial state (MODEL.md §4): grains placed without overlap from the seed, then settled under
// gravity in the held cavity until at rest. The settled state, in the cavity frame, can be
// saved and reused by every run that shares the geometry, grains and seed.
#include <cstdint>
#include <string>

#include "engine/system/particles.hpp"
#include "engine/system/system.hpp"

namespace gds {

struct SettledState {
  std::uint64_t key = 0;  // hash of what the settled packing depends on (settle_key)
  SoA3 x_rel;             // positions relative to the cavity floor centre
  SoA3 v, w;
  double settle_time_s = 0;
  long long settle_steps = 0;
  double final_ke_per_grain_J = 0;
  std::string failure;  // empty: settled; otherwise why the grains did not come to rest
  std::string hint;     // what would help
};

// The step used for settling (SettleConfig::dt_s, or its automatic value).
double settle_dt(const Scene& scene);
// What the settled packing depends on: geometry, grains, contact law, gravity, settle dt, seed.
std::uint64_t settle_key(const Scene& scene);

// Seeded lattice-with-jitter placement inside the free space (throws InputError if the grains
// cannot be placed).
void place_grains(const Scene& scene, const CavityGeometry& geo, SoA3& x_rel);

// Places and settles. If the grains do not come to rest in settle.max_time, or settling goes
// unstable, the returned state says so in `failure` (the run is then stored as unstable).
SettledState settle(const Scene& scene, bool progress);

// Puts a settled state into a system whose cavity is at its starting height.
void load_settled(System& sys, const SettledState& st);

void save_settled(const SettledState& st, const std::string& path);
SettledState read_settled(const std::string& path);

}  // namespace gds
