#pragma once
// A synthetic response over (U/r, f) for the refinement tests (SweepOptions::synthetic): no DEM,
// a known boundary. The verdict is chaotic above the curve f_b(U/r) = 12 Hz + 4 Hz * U/r (+ a
// shift per geometry and per seed), periodic (period 1) below; eta is a smooth step across the
// same curve, monotone in each axis (rising with f, falling with U/r); m/m_p = 1 - eta / 2.
#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "sweeps/plan.hpp"
#include "sweeps/run_columns.hpp"

namespace synthetic {

struct Response {
  double obstacles_shift = 2.0;  // Hz: the obstacle cavity's boundary lies higher
  double seed_shift = 0.0;       // Hz per seed above the first: the seeds disagree in a band
  double width = 0.6;            // Hz: the width of eta's step
  int sleep_ms = 0;              // each run takes this long (kill tests)

  double boundary(double u_r, const std::string& geometry, double seed) const {
    return 12.0 + 4.0 * u_r + (geometry == "obstacles" ? obstacles_shift : 0.0) + (seed > 1 ? seed_shift * (seed - 1) : 0.0);
  }
  bool chaotic(double u_r, double f, const std::string& geometry, double seed) const { return f > boundary(u_r, geometry, seed); }
  double eta(double u_r, double f, const std::string& geometry, double seed) const {
    return 0.1 + 0.2 * (1.0 + std::tanh((f - boundary(u_r, geometry, seed)) / width));
  }

  gds::sweep::RunRow operator()(const gds::sweep::PlannedRun& r) const {
    using gds::sweep::run_column;
    if (sleep_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms));
    const double u = r.scene.drive.amplitude_m / r.scene.particles.radius_m, f = r.scene.drive.frequency_Hz;
    const double seed = static_cast<double>(r.scene.seed);
    gds::sweep::RunRow row;
    row.status = "completed";
    const bool c = chaotic(u, f, r.geometry, seed);
    row.texts[run_column("chaos_verdict")] = c ? "chaotic" : "periodic";
    row.numbers[run_column("chaos_period")] = c ? NAN : 1.0;
    const double e = eta(u, f, r.geometry, seed);
    row.numbers[run_column("eta")] = e;
    row.numbers[run_column("mass_ratio")] = 1.0 - 0.5 * e;
    row.numbers[run_column("periods")] = 100;
    return row;
  }
};

}  // namespace synthetic
