#pragma once
// Tiny sweeps for the tests: 20 grains, dt 5e-7 s, 0.2 s driven (a few tenths of a second each).
#include <unistd.h>

#include <filesystem>
#include <string>

#include "engine/common/input_error.hpp"
#include "sweeps/plan.hpp"
#include "sweeps/sweep.hpp"

namespace tiny {

// The [set] of the tiny sweeps, `driven` the lines that say how long they are driven.
inline std::string set_with(const std::string& driven) {
  return "\n[set]\n\"particles.count\" = 20\n\"time.dt\" = 5e-7\n" + driven +
         "\"record.signals\" = [\"z\", \"F\"]\n\"record.sample_rate\" = 500.0\n";
}

inline const std::string kSet = set_with("\"time.duration\" = 0.2\n\"time.transient\" = 0.05\n");

// 2 geometries x 2 U x 2 f = 8 runs.
inline std::string plan(const std::string& extra_axes = "", const std::string& extra = "") {
  return std::string("name = \"tiny\"\nbase = \"flat\"\n") + kSet + "\n[axes]\ngeometry = [\"flat\", \"obstacles\"]\nU_r = [0.5, 1.5]\nf = [12.0, 15.0]\n" +
         extra_axes + "\n" + extra;
}

// A fresh empty folder under the build's temp dir.
inline std::string fresh_dir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path p = fs::temp_directory_path() / ("gdsweep_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p.string();
}

// The key the InputError of parse_plan(text) names, "(no error)" if it parses.
inline std::string plan_error_key(const std::string& text) {
  try {
    gds::sweep::parse_plan(text);
  } catch (const gds::InputError& e) {
    return e.key();
  }
  return "(no error)";
}

// Sweep options for a test: folder, threads, no progress output.
inline gds::sweep::SweepOptions quiet(const std::string& dir, int threads) {
  gds::sweep::SweepOptions o;
  o.dir = dir;
  o.threads = threads;
  o.progress = "none";
  return o;
}

}  // namespace tiny
