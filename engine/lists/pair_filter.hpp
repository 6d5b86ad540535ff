#pragma once
// The grain pairs of a list that are closer than a distance, in list order. One pass, used at two
// levels: the near lists are refined from the outer Verlet lists with it (engine/lists/neighbor_list.cpp,
// cut = 2r + inner skin), and the pair forces start with it when few near pairs touch
// (engine/system/system.cpp, cut = 2r). Both run it every few steps over hundreds to thousands of pairs,
// so it is written for speed: from the positions in rows, eight pairs at a time where the CPU has
// AVX-512F.
#include <cstddef>

namespace gds {

// The output arrays must hold n + kPairFilterSlack entries: the vector version stores sixteen at a
// time, and what lies past the returned count is scratch.
inline constexpr std::size_t kPairFilterSlack = 16;

// The grains' positions as rows of kPositionRow doubles, (x, y, z, 0), on 32-byte boundaries
// (rows + kPositionRow * i for grain i): what pairs_closer_than reads, two loads per pair.
inline constexpr long kPositionRow = 4;
void pack_position_rows(long n, const double* x0, const double* x1, const double* x2, double* rows);
void pack_position_rows_scalar(long n, const double* x0, const double* x1, const double* x2, double* rows);

// Writes to (oi, oj) the pairs q of (pi, pj) with |x_i - x_j|^2 < cut2, the square formed as
// (dx dx + dy dy) + dz dz (a NaN position: not kept), and to od2 (when given) their squares;
// returns their count. The positions are read from rows (pack_position_rows).
std::size_t pairs_closer_than(std::size_t n, const int* pi, const int* pj, const double* position_rows, double cut2, int* oi,
                              int* oj, double* od2 = nullptr);

// The portable version, which the test compares with the one chosen (the same pairs, in order).
std::size_t pairs_closer_than_scalar(std::size_t n, const int* pi, const int* pj, const double* position_rows, double cut2,
                                     int* oi, int* oj, double* od2 = nullptr);

// The pairs q with d2[q] < limit (a stored square, no positions read), into (oi, oj) as above.
std::size_t pairs_below(std::size_t n, const int* pi, const int* pj, const double* d2, double limit, int* oi, int* oj);
std::size_t pairs_below_scalar(std::size_t n, const int* pi, const int* pj, const double* d2, double limit, int* oi,
                               int* oj);

}  // namespace gds
