// engine/lists/pair_filter.hpp: the pairs of a list closer than a distance, in list order. The version
// the CPU runs (eight pairs at a time from the position rows where it has AVX-512F; pairs_below
// sixteen at a time) must keep exactly the pairs the definition keeps, |x_i - x_j|^2 < cut2 with
// the square formed as (dx dx + dy dy) + dz dz: at every list length around the blocks, with
// pairs kept and dropped anywhere in a block, at exactly the cut (not kept) and with NaN
// positions (not kept). The rows themselves must hold every grain's position.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ostream>
#include <iostream>
#include <limits>
#include <memory>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "engine/lists/pair_filter.hpp"
#include "engine/system/simd.hpp"

namespace gds {
namespace {

struct Case {
  std::vector<double> x0, x1, x2;
  std::vector<int> pi, pj;
};

Case random_case(std::mt19937_64& rng, int grains, std::size_t pairs) {
  Case c;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < grains; ++k) {
    c.x0.push_back(u(rng));
    c.x1.push_back(u(rng));
    c.x2.push_back(u(rng));
  }
  std::uniform_int_distribution<int> g(0, grains - 1);
  while (c.pi.size() < pairs) {
    const int i = g(rng), j = g(rng);
    if (i == j) continue;
    c.pi.push_back(std::min(i, j));
    c.pj.push_back(std::max(i, j));
  }
  return c;
}

// A kept pair and its square.
struct Kept {
  int i, j;
  double d2;
  bool operator==(const Kept& o) const { return i == o.i && j == o.j && std::memcmp(&d2, &o.d2, sizeof d2) == 0; }
};
std::ostream& operator<<(std::ostream& os, const Kept& k) { return os << "(" << k.i << ", " << k.j << ", " << k.d2 << ")"; }

double square(const Case& c, std::size_t q) {
  const int i = c.pi[q], j = c.pj[q];
  const double dx = c.x0[i] - c.x0[j], dy = c.x1[i] - c.x1[j], dz = c.x2[i] - c.x2[j];
  return (dx * dx + dy * dy) + dz * dz;
}

std::vector<Kept> by_definition(const Case& c, double cut2) {
  std::vector<Kept> out;
  for (std::size_t q = 0; q < c.pi.size(); ++q)
    if (square(c, q) < cut2) out.push_back({c.pi[q], c.pj[q], square(c, q)});
  return out;
}

using Filter = std::size_t (*)(std::size_t, const int*, const int*, const double*, const double*, const double*, double,
                               int*, int*, double*);

// The filter's pairs, with their squares; and without asking for the squares, which must give the
// same pairs.
std::vector<Kept> filtered(Filter f, const Case& c, double cut2) {
  const std::size_t n = c.pi.size();
  std::vector<int> oi(n + kPairFilterSlack, -7), oj(n + kPairFilterSlack, -7);
  std::vector<double> d2(n + kPairFilterSlack, -7.0);
  const std::size_t m =
      f(n, c.pi.data(), c.pj.data(), c.x0.data(), c.x1.data(), c.x2.data(), cut2, oi.data(), oj.data(), d2.data());
  std::vector<int> bi(n + kPairFilterSlack, -7), bj(n + kPairFilterSlack, -7);
  const std::size_t mb = f(n, c.pi.data(), c.pj.data(), c.x0.data(), c.x1.data(), c.x2.data(), cut2, bi.data(), bj.data(), nullptr);
  std::vector<Kept> out;
  for (std::size_t q = 0; q < m; ++q) out.push_back({oi[q], oj[q], d2[q]});
  EXPECT_EQ(mb, m);
  for (std::size_t q = 0; q < std::min(m, mb); ++q) EXPECT_TRUE(bi[q] == oi[q] && bj[q] == oj[q]) << q;
  return out;
}

// A filter called with position columns: the rows packed from them first (pack_position_rows),
// for the grains the pairs name, in a 64-byte aligned buffer.
template <std::size_t (*Rows)(std::size_t, const int*, const int*, const double*, double, int*, int*, double*)>
std::size_t from_rows(std::size_t n, const int* pi, const int* pj, const double* x0, const double* x1, const double* x2,
                      double cut2, int* oi, int* oj, double* od2) {
  int grains = 0;
  for (std::size_t q = 0; q < n; ++q) grains = std::max({grains, pi[q] + 1, pj[q] + 1});
  const std::size_t bytes = (sizeof(double) * kPositionRow * grains + 63) / 64 * 64 + 64;
  std::unique_ptr<double, decltype(&std::free)> rows(static_cast<double*>(std::aligned_alloc(64, bytes)), &std::free);
  pack_position_rows(grains, x0, x1, x2, rows.get());
  return Rows(n, pi, pj, rows.get(), cut2, oi, oj, od2);
}

// pairs_below on stored squares: the pairs with d2 < limit, in order.
using Below = std::size_t (*)(std::size_t, const int*, const int*, const double*, double, int*, int*);
std::vector<std::pair<int, int>> below(Below f, const Case& c, const std::vector<double>& d2, double limit) {
  const std::size_t n = c.pi.size();
  std::vector<int> oi(n + kPairFilterSlack, -7), oj(n + kPairFilterSlack, -7);
  const std::size_t m = f(n, c.pi.data(), c.pj.data(), d2.data(), limit, oi.data(), oj.data());
  std::vector<std::pair<int, int>> out;
  for (std::size_t q = 0; q < m; ++q) out.emplace_back(oi[q], oj[q]);
  return out;
}

TEST(PairFilter, KeepsExactlyThePairsCloserThanTheCutInListOrder) {
  if (!cpu_has_avx512f()) std::cout << "note: this CPU has no AVX-512F; the scalar version is the one run\n";
  std::mt19937_64 rng(5);
  int partly_kept = 0;
  for (std::size_t pairs = 0; pairs <= 70; ++pairs)
    for (const double keep_fraction : {0.0, 0.1, 0.5, 0.9, 1.0}) {
      Case c = random_case(rng, 37, pairs);
      // the cut at a quantile of the pairs' distances: that fraction of them kept
      std::vector<double> d2;
      for (std::size_t q = 0; q < pairs; ++q) {
        const int i = c.pi[q], j = c.pj[q];
        const double dx = c.x0[i] - c.x0[j], dy = c.x1[i] - c.x1[j], dz = c.x2[i] - c.x2[j];
        d2.push_back((dx * dx + dy * dy) + dz * dz);
      }
      std::sort(d2.begin(), d2.end());
      const double cut2 = pairs == 0 ? 1.0 : keep_fraction >= 1.0 ? 4.0 : d2[static_cast<std::size_t>(keep_fraction * (pairs - 1))];
      const auto want = by_definition(c, cut2);
      const std::string where = std::to_string(pairs) + " pairs, cut at fraction " + std::to_string(keep_fraction);
      EXPECT_EQ(filtered(from_rows<pairs_closer_than>, c, cut2), want) << where;
      EXPECT_EQ(filtered(from_rows<pairs_closer_than_scalar>, c, cut2), want) << where;
      partly_kept += !want.empty() && want.size() < pairs ? 1 : 0;
      // the same cut on the squares themselves
      std::vector<double> sq(pairs);
      for (std::size_t q = 0; q < pairs; ++q) sq[q] = square(c, q);
      std::vector<std::pair<int, int>> want_pairs;
      for (const Kept& k : want) want_pairs.emplace_back(k.i, k.j);
      EXPECT_EQ(below(pairs_below, c, sq, cut2), want_pairs) << where;
      EXPECT_EQ(below(pairs_below_scalar, c, sq, cut2), want_pairs) << where;
    }
  EXPECT_GT(partly_kept, 150);  // of the 213 cases with a cut strictly inside (a few short lists keep none)
}

TEST(PairFilter, APairAtExactlyTheCutOrWithANaNPositionIsNotKept) {
  Case c;
  // grain 0 at the origin; 1 at distance exactly 0.5 (0.25 = 0.5^2 exactly); 2 just inside; 3 NaN
  c.x0 = {0.0, 0.5, std::nextafter(0.5, 0.0), std::numeric_limits<double>::quiet_NaN(), 0.1};
  c.x1 = {0.0, 0.0, 0.0, 0.0, 0.0};
  c.x2 = {0.0, 0.0, 0.0, 0.0, 0.0};
  for (int rep = 0; rep < 5; ++rep)  // 20 pairs: a full block and a partial one
    for (int j = 1; j <= 4; ++j) {
      c.pi.push_back(0);
      c.pj.push_back(j);
    }
  const double inside = std::nextafter(0.5, 0.0) * std::nextafter(0.5, 0.0);
  const std::vector<Kept> one_block = {{0, 2, inside}, {0, 4, 0.1 * 0.1}};
  std::vector<Kept> want;
  for (int rep = 0; rep < 5; ++rep) want.insert(want.end(), one_block.begin(), one_block.end());
  EXPECT_EQ(filtered(from_rows<pairs_closer_than>, c, 0.25), want);
  EXPECT_EQ(filtered(from_rows<pairs_closer_than_scalar>, c, 0.25), want);
}

// The rows hold each grain's (x, y, z, 0) whatever the grain count around the blocks of eight.
TEST(PairFilter, PositionRowsHoldEachGrainsPosition) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (long n = 0; n <= 27; ++n) {
    std::vector<double> x0(n), x1(n), x2(n);
    for (long k = 0; k < n; ++k) x0[k] = u(rng), x1[k] = u(rng), x2[k] = u(rng);
    const std::size_t bytes = (sizeof(double) * kPositionRow * n + 63) / 64 * 64 + 64;
    std::unique_ptr<double, decltype(&std::free)> rows(static_cast<double*>(std::aligned_alloc(64, bytes)), &std::free);
    std::fill(rows.get(), rows.get() + kPositionRow * n, -7.0);
    pack_position_rows(n, x0.data(), x1.data(), x2.data(), rows.get());
    for (long k = 0; k < n; ++k) {
      const double* r = rows.get() + kPositionRow * k;
      EXPECT_TRUE(r[0] == x0[k] && r[1] == x1[k] && r[2] == x2[k] && r[3] == 0.0) << n << " grains, grain " << k;
    }
  }
}

}  // namespace
}  // namespace gds
