#pragma once
// The HDF5 file of one run (layout in README.md, "HDF5 layout"). Written to a temporary file
// and renamed, so a reader never sees a half-written result.
#include <string>

#include "engine/output/h5.hpp"
#include "engine/run/run.hpp"

namespace gds {

inline constexpr int kRunFormatVersion = 1;

// Writes the run into `group` (a file's root, or a per-run group of a sweep store).
void write_run(const RunResult& run, const h5::Group& group);
// Writes a standalone run file atomically (path.tmp.<pid>, then rename).
void write_run_file(const RunResult& run, const std::string& path);

std::string utc_now_iso();

}  // namespace gds
