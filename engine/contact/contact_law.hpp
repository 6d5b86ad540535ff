#pragma once
// MODEL.md §3, the contact law of every pair (grain-grain, grain-wall, grain-cone, grain-obstacle):
// Hertz-Kuwabara-Kono normal force and regularised Coulomb friction without tangential spring or
// history. Everything that depends on the law is here and in contact_law.cpp: its parameters
// derived from the scene (stiffness per pair kind, damping, friction), the evaluator, the elastic
// energy, the contact time of an impact, the step's stability bound and the step rule's stretch.
// A new law replaces these two files (and its keys in scene.hpp / scene_toml.cpp).
// The evaluator is one small inline function (HOOMD's EvaluatorPairLJ is the model): the loops in
// system.cpp (System::evaluate_pair_forces, evaluate_boundary_forces) compute the geometry
// (overlap, normal, relative velocity) over arrays of contacts and call it; no virtual call.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/surfaces/geometry.hpp"
#include "engine/scene/scene.hpp"

namespace gds {

// Effective modulus and radius of §3: 1/E* = sum (1-nu^2)/E, 1/R* = sum 1/R (R = inf: a plane).
inline double effective_modulus(double E1, double nu1, double E2, double nu2) {
  return 1.0 / ((1.0 - nu1 * nu1) / E1 + (1.0 - nu2 * nu2) / E2);
}
inline double hertz_stiffness(double E_star, double R_star) {  // k_n = 4/3 E* sqrt(R*)
  return 4.0 / 3.0 * E_star * std::sqrt(R_star);
}

// The per-contact coefficients of the evaluator (the same for every pair kind).
struct ContactLaw {
  double gamma_n = 0;  // kg s^-1 m^-1/2
  double gamma_t = 0;  // kg s^-1 m^-1/2
  double mu = 0;
};

// The law's parameters of one scene (§3): k_n per pair kind and the coefficients.
struct ContactParameters {
  double k_grain = 0, k_wall = 0;  // k_n grain-grain, grain-plane (walls and cone; N/m^1.5)
  std::vector<double> k_obstacle;  // k_n grain-obstacle, per obstacle of the geometry
  ContactLaw law;
};
ContactParameters contact_parameters(const Scene& scene, const CavityGeometry& geo);

// Duration of a grain-grain impact at normal speed v (damping off), §3.
double contact_time(const Scene& scene, double v);
// Contact time of the scene's law over that of the material's own (contact.softening = 1):
// s^(2/5), eq. (12); the factor of a validated step, eq. (13).
double contact_time_scale(const Scene& scene);
// How the contact time of an impact at v compares with one at v_ref: tc(v) / tc(v_ref), the
// stretch of the step rule, eq. (7).
double contact_time_stretch(double v_ref, double v);
// Velocity-Verlet stability bound: omega dt < 2 for the stiffest linearised contact (grain-grain
// or grain-wall) at impact speed v (at least 0.1 m/s).
double stability_dt_bound(const Scene& scene, double v);

// Result of one contact evaluation: the force on body i, its tangential part (for the torque)
// and the power dissipated in the contact (normal damping + friction, >= 0).
struct ContactForce {
  Eigen::Vector3d force;
  Eigen::Vector3d tangential;
  double dissipation_W;
};

// The law in scalars, for the loops over many contacts (no Eigen temporaries, so the compiler
// vectorises across contacts). a: overlap (> 0), n: unit normal from j to i, v: velocity of i's
// contact point relative to j's.
// F_n = k_n a^{3/2} - gamma_n v_n sqrt(a), clamped at F_n >= 0;
// F_t = -min(gamma_t |v_t| sqrt(a), mu F_n) v_t / |v_t|.
// Dissipation: the power the contact takes from the relative motion beyond the elastic part,
// (k_n a^{3/2} - F_n) v_n - F_t . v_t (eq. of §6; >= 0 for every branch of the clamp).
struct ScalarForce {
  double fx, fy, fz;  // force on i
  double tx, ty, tz;  // its tangential part (for the torque)
  double dissipation_W;
};
inline ScalarForce contact_law_scalar(const ContactLaw& law, double k_n, double a, double nx, double ny, double nz, double vx,
                                      double vy, double vz) {
  const double sqrt_a = std::sqrt(a);
  const double elastic = k_n * a * sqrt_a;
  const double v_n = vx * nx + vy * ny + vz * nz;
  const double F_n = std::max(elastic - law.gamma_n * v_n * sqrt_a, 0.0);
  const double tx = vx - v_n * nx, ty = vy - v_n * ny, tz = vz - v_n * nz;
  const double v_t_mag = std::sqrt(tx * tx + ty * ty + tz * tz);
  const double F_t_mag = std::min(law.gamma_t * v_t_mag * sqrt_a, law.mu * F_n);
  // A contact without sliding (v_t = 0) has no tangential force. The division is done always, by
  // a number that is v_t_mag whenever v_t_mag > 0, so a loop over contacts needs no branch.
  const double ratio = -F_t_mag / std::max(v_t_mag, std::numeric_limits<double>::denorm_min());
  const double scale = v_t_mag > 0.0 ? ratio : 0.0;
  const double Tx = scale * tx, Ty = scale * ty, Tz = scale * tz;
  return {F_n * nx + Tx, F_n * ny + Ty, F_n * nz + Tz, Tx, Ty, Tz, (elastic - F_n) * v_n + F_t_mag * v_t_mag};
}

// The same law on Eigen vectors: the readable form, for the tests and single contacts.
inline ContactForce evaluate_contact(const ContactLaw& law, double k_n, double a, const Eigen::Vector3d& n,
                                     const Eigen::Vector3d& v) {
  const ScalarForce f = contact_law_scalar(law, k_n, a, n.x(), n.y(), n.z(), v.x(), v.y(), v.z());
  return {{f.fx, f.fy, f.fz}, {f.tx, f.ty, f.tz}, f.dissipation_W};
}

// Elastic energy stored in a Hertz contact, (2/5) k_n a^{5/2} (§6).
inline double contact_elastic_energy(double k_n, double a) { return 0.4 * k_n * a * a * std::sqrt(a); }

}  // namespace gds
