#pragma once
// The serialised state of one System, shared by the checkpoints (engine/checkpoint), the twin runs'
// state inside them (engine/twins) and a continuation run's final state (sweeps/store).
#include <string>

#include "engine/output/h5.hpp"
#include "engine/system/particles.hpp"
#include "engine/system/system.hpp"

namespace gds {

// The whole evolving state of one System (grains with their last forces, primary mass, clock as
// attributes `step` and `time`, outer neighbour lists, energy account, list bookkeeping) in
// groups `grains`, `system`, `lists` of `group` (the near lists are refined on restore): the main
// run's at the checkpoint's root, each twin's under /twins/pair_<k>. Reading throws h5::Error on a damaged or foreign state.
// The lists carry the skin they were built with (`lists/@skin`); read into a System of another
// skin, they are rebuilt at the present positions (no result changes).
void write_system_state(const h5::Group& group, const System& sys);
void read_system_state(const h5::Group& group, System& sys);

// A grain array (n x 3) as an n x 3 matrix dataset `name` of `g`, and back (throws h5::Error when
// it has not 3 columns).
void write_rows(const h5::Group& g, const std::string& name, const SoA3& a);
void read_rows(const h5::Group& g, const std::string& name, SoA3& a);

}  // namespace gds
