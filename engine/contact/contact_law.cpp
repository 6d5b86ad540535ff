// MODEL.md §3: the law's scene-derived quantities (engine/contact/contact_law.hpp).
#include "engine/contact/contact_law.hpp"

#include <algorithm>
#include <cmath>

namespace gds {

namespace {

// The law's E* of a pair kind, softened by contact.softening: k_n / s of eq. (9) for every
// stiffness, contact time and bound below (s = 1: the material's own, the same bits).
double grain_grain_modulus(const Scene& s) {
  const auto& p = s.particles;
  return effective_modulus(p.youngs_modulus_Pa, p.poisson_ratio, p.youngs_modulus_Pa, p.poisson_ratio) / s.contact.softening;
}
double grain_wall_modulus(const Scene& s) {
  const auto& p = s.particles;
  return effective_modulus(p.youngs_modulus_Pa, p.poisson_ratio, s.walls.youngs_modulus_Pa, s.walls.poisson_ratio) / s.contact.softening;
}

}  // namespace

ContactParameters contact_parameters(const Scene& s, const CavityGeometry& geo) {
  const double r = s.particles.radius_m, E_gg = grain_grain_modulus(s), E_gw = grain_wall_modulus(s);
  ContactParameters c;
  c.k_grain = hertz_stiffness(E_gg, 0.5 * r);
  c.k_wall = hertz_stiffness(E_gw, r);
  for (const auto& o : geo.obstacles) c.k_obstacle.push_back(hertz_stiffness(E_gw, r * o.radius_m / (r + o.radius_m)));
  // eq. (9): damping / s^(3/5) keeps beta of eq. (11), and with it e(v), at k_n / s
  const double damping = std::pow(s.contact.softening, -0.6);
  c.law = {s.contact.gamma_n * damping, s.contact.gamma_t * damping, s.contact.mu};
  return c;
}

double contact_time(const Scene& s, double v) {
  const double E = grain_grain_modulus(s);
  const double R = 0.5 * s.particles.radius_m, m = 0.5 * grain_mass_kg(s);
  return 2.87 * std::pow(m * m / (R * E * E * v), 0.2);
}

double contact_time_scale(const Scene& s) { return std::pow(s.contact.softening, 0.4); }

// eq. (7): the Hertz contact time goes as v^(-1/5)
double contact_time_stretch(double v_ref, double v) { return std::pow(v_ref / v, 0.2); }

double stability_dt_bound(const Scene& s, double v_impact) {
  const double v = std::max(v_impact, 0.1);
  const double m = grain_mass_kg(s);
  auto omega = [&](double k, double m_eff) {
    const double a_max = std::pow(5.0 * m_eff * v * v / (4.0 * k), 0.4);  // Hertz maximum overlap
    return std::sqrt(1.5 * k * std::sqrt(a_max) / m_eff);                // linearised stiffness
  };
  const double r = s.particles.radius_m;
  const double w_max = std::max(omega(hertz_stiffness(grain_grain_modulus(s), 0.5 * r), 0.5 * m), omega(hertz_stiffness(grain_wall_modulus(s), r), m));
  return 2.0 / w_max;
}

}  // namespace gds
