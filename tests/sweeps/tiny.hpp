#pragma once
// Tiny sweeps for the tests: 20 grains, dt 5e-7 s, 0.2 s driven (a few tenths of a second each).
#include <unistd.h>

#include <filesystem>
#include <string>

#include "engine/input_error.hpp"
#include "sweeps/plan.hpp"
#include "sweeps/sweep.hpp"

namespace tiny {

inline const char* kSet = R"(
[set]
"particles.count" = 20
"time.dt" = 5e-7
"time.duration" = 0.2
"time.transient" = 0.05
"record.signals" = ["z", "F"]
"record.sample_rate" = 500.0
)";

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
