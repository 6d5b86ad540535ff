#pragma once
// The numbers of MODEL.md as literals, and the closed forms of §3 written out from them, for the
// validation tests: expectations computed here never read the code under test (no Material, no
// derive_material, no scene defaults).
#include <cmath>
#include <numbers>

namespace gds::model_md {

// §3 table
inline constexpr double r = 0.003;            // particle radius, m
inline constexpr double density = 8030.0;     // kg/m^3
inline constexpr double E = 2.03e11;          // Young's modulus, N/m^2
inline constexpr double nu = 0.28;            // Poisson's ratio
inline constexpr double mu = 0.3;             // dynamic friction
inline constexpr double gamma_n = 3.660e3;    // normal damping, kg s^-1 m^-1/2
inline constexpr double gamma_t = 1.098e4;    // shear damping, kg s^-1 m^-1/2
inline constexpr int N = 250;                 // number of particles
// §1 table
inline constexpr double M = 2.37;    // primary mass, kg
inline constexpr double K = 21500;   // spring, N/m
inline constexpr double C = 7.6;     // dashpot, N s/m
inline constexpr double g = 9.8;     // gravity, m/s^2
inline constexpr double f = 15.0;    // drive frequency, Hz

// §3: m = density 4/3 pi r^3, I = 2/5 m r^2 (the formula, not the code's value).
inline double mass() { return density * 4.0 / 3.0 * std::numbers::pi * r * r * r; }
inline double inertia() { return 0.4 * mass() * r * r; }

// §3: 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j, 1/R* = 1/R_i + 1/R_j, k_n = 4/3 E* sqrt(R*).
inline double E_star(double E1, double nu1, double E2, double nu2) { return 1.0 / ((1 - nu1 * nu1) / E1 + (1 - nu2 * nu2) / E2); }
inline double k_n(double E_s, double R_s) { return 4.0 / 3.0 * E_s * std::sqrt(R_s); }
inline double k_grain() { return k_n(E_star(E, nu, E, nu), r / 2); }  // R* = r/2
inline double k_wall() { return k_n(E_star(E, nu, E, nu), r); }       // steel walls, R_wall = inf

}  // namespace gds::model_md
