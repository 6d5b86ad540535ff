#pragma once
// Bit-identity of two runs' results (resume, twins on/off, thread counts): fundamentals, energy
// account, every signal, the stroboscopic samples, and the step and neighbour-list counts.
#include <gtest/gtest.h>

#include "engine/run/run.hpp"

namespace gds::test {

// same_lists = false: runs whose neighbour lists differ (other skins), which must still give the
// same results but rebuild their lists at other steps.
inline void expect_same_run(const RunResult& a, const RunResult& b, bool same_lists = true) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.fundamentals.A_F, b.fundamentals.A_F);
  EXPECT_EQ(a.fundamentals.phi_F, b.fundamentals.phi_F);
  EXPECT_EQ(a.fundamentals.A_G, b.fundamentals.A_G);
  EXPECT_EQ(a.fundamentals.phi_G, b.fundamentals.phi_G);
  EXPECT_EQ(a.fundamentals.eta, b.fundamentals.eta);
  EXPECT_EQ(a.fundamentals.mass_ratio, b.fundamentals.mass_ratio);
  EXPECT_EQ(a.fundamentals.periods, b.fundamentals.periods);
  EXPECT_EQ(a.energy.work_F_J, b.energy.work_F_J);
  EXPECT_EQ(a.energy.dissipated_J, b.energy.dissipated_J);
  EXPECT_EQ(a.energy.residual_J, b.energy.residual_J);
  EXPECT_EQ(a.t, b.t);
  for (int k = 0; k < kSignalCount; ++k) EXPECT_EQ(a.signals[k], b.signals[k]) << signal_name(static_cast<Signal>(k));
  ASSERT_EQ(a.strobe.size(), b.strobe.size());
  for (std::size_t i = 0; i < a.strobe.size(); ++i) {
    EXPECT_EQ(a.strobe[i].t, b.strobe[i].t);
    EXPECT_EQ(a.strobe[i].z, b.strobe[i].z);
    EXPECT_EQ(a.strobe[i].zdot, b.strobe[i].zdot);
  }
  EXPECT_EQ(a.provenance.steps, b.provenance.steps);
  if (same_lists) {
    EXPECT_EQ(a.provenance.rebuilds, b.provenance.rebuilds);
  }
  EXPECT_EQ(a.provenance.max_overlap_m, b.provenance.max_overlap_m);
}

}  // namespace gds::test
