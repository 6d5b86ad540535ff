#pragma once
// Grain state as structure of arrays: one Eigen column per Cartesian component, so that the
// integration loops stream through contiguous memory and vectorise (MODEL.md §4).
#include <Eigen/Core>
#include <vector>

namespace gds {

using SoA3 = Eigen::Array<double, Eigen::Dynamic, 3>;  // column-major: x[], y[], z[]

struct GrainState {
  SoA3 x;    // position, lab frame (m)
  SoA3 v;    // velocity (m/s)
  SoA3 w;    // angular velocity (rad/s); orientation is not needed for spheres
  SoA3 f;    // contact force (N), gravity excluded
  SoA3 tau;  // contact torque (N m)

  explicit GrainState(int n = 0) { resize(n); }
  void resize(int n) {
    for (SoA3* a : {&x, &v, &w, &f, &tau}) a->setZero(n, 3);
  }
  int size() const { return static_cast<int>(x.rows()); }
};

// Row-major N x 3 copies for files (HDF5 datasets are row-major).
inline std::vector<double> soa_to_rows(const SoA3& a) {
  std::vector<double> out(static_cast<std::size_t>(a.rows()) * 3);
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (int c = 0; c < 3; ++c) out[static_cast<std::size_t>(i) * 3 + c] = a(i, c);
  return out;
}
inline SoA3 soa_from_rows(const std::vector<double>& v, std::size_t rows) {
  SoA3 a(static_cast<Eigen::Index>(rows), 3);
  for (std::size_t i = 0; i < rows; ++i)
    for (int c = 0; c < 3; ++c) a(static_cast<Eigen::Index>(i), c) = v[i * 3 + c];
  return a;
}

inline Eigen::Vector3d row3(const SoA3& a, int i) { return {a(i, 0), a(i, 1), a(i, 2)}; }
inline void add_row3(SoA3& a, int i, const Eigen::Vector3d& d) {
  a(i, 0) += d.x(); a(i, 1) += d.y(); a(i, 2) += d.z();
}

}  // namespace gds
