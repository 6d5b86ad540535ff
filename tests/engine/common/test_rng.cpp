// The random streams and number texts are part of the results: grain placement, the analysis'
// surrogates and bootstrap, run ids. These pin them (the streams' values are from the two
// generators before they were merged into engine/common/rng.hpp), so a change shows here first.
#include <gtest/gtest.h>

#include <limits>

#include "engine/common/number_text.hpp"
#include "engine/run/progress.hpp"
#include "engine/common/rng.hpp"

using namespace gds;

TEST(Rng, KeyedStreamIsPinned) {  // the placement's seeding and below()
  Rng r(7, 0x706c616365ULL /* "place" */);
  EXPECT_EQ(r.next(), 0x0bb3cc4a03b87172ULL);
  EXPECT_EQ(r.next(), 0xf5fb30361048c79fULL);
  EXPECT_EQ(r.next(), 0x81be58f53b9011aaULL);
  EXPECT_EQ(r.below(1000), 153u);
  EXPECT_EQ(r.below(7), 2u);
}

TEST(Rng, FromSeedStreamIsPinned) {  // the analysis' seeding, below_scaled() and normal()
  auto r = Rng::from_seed(42);
  EXPECT_EQ(r.next(), 0x15780b2e0c2ec716ULL);
  EXPECT_EQ(r.next(), 0x6104d9866d113a7eULL);
  EXPECT_EQ(r.next(), 0xae17533239e499a1ULL);
  EXPECT_EQ(r.below_scaled(1000), 924u);
  EXPECT_EQ(r.below_scaled(7), 6u);
  EXPECT_EQ(r.normal(), -0.13887353148137663);
  EXPECT_EQ(r.normal(), -0.71001444434809369);
}

TEST(NumberText, Formats) {
  EXPECT_EQ(shortest_text(0.1), "0.1");
  EXPECT_EQ(shortest_text(1e-5), "1e-05");
  EXPECT_EQ(significant_text(1234567.0), "1.235e+06");
  EXPECT_EQ(significant_text(0.000123456, 3), "0.000123");
  EXPECT_EQ(printf_text("%.3g", 2.0 / 3.0), "0.667");
  EXPECT_EQ(hex64(0xabcULL), "0000000000000abc");
}

TEST(Progress, FormatDuration) {
  EXPECT_EQ(Progress::format_duration(42.4), "42s");
  EXPECT_EQ(Progress::format_duration(187), "3m07s");
  EXPECT_EQ(Progress::format_duration(7500), "2h05m");
  EXPECT_EQ(Progress::format_duration(std::numeric_limits<double>::quiet_NaN()), "?");
}
