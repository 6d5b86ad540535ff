#include "engine/run/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gds {

bool signal_needs_energy(Signal s) {
  return s == Signal::dissipated_energy || s == Signal::energy_residual;
}

Fundamentals fundamentals_from(std::complex<double> F, std::complex<double> G, double M, double m_p, double g, long long periods) {
  Fundamentals f;
  f.A_F = 2.0 * std::abs(F);
  f.phi_F = std::arg(F);
  f.A_G = 2.0 * std::abs(G);
  f.phi_G = std::arg(G);
  // eq. (5): phi = phi_z - phi_F with phi_z = phi_G + pi; tan is pi-periodic, so
  // eta = tan(phi_G - phi_F) (no wrapping needed).
  f.eta = std::tan(f.phi_G + std::numbers::pi - f.phi_F);
  f.apparent_mass_kg = f.A_G > 0 ? f.A_F / f.A_G - M : 0.0;  // eq. (6)
  f.mass_ratio = m_p > 0 ? f.apparent_mass_kg / m_p : 0.0;
  f.A_G_over_g = g > 0 ? f.A_G / g : 0.0;
  f.periods = periods;
  return f;
}

Recorder::Recorder(const Scene& scene, const System& sys) : scene_(scene) {
  const double dt = sys.dt();
  T_ = 1.0 / scene.drive.frequency_Hz;
  omega_ = 2.0 * std::numbers::pi * scene.drive.frequency_Hz;
  spp_ = steps_per_period(scene);
  total_ = std::llround(driven_time_s(scene) / dt);
  // Measurement over whole periods: start at the first period boundary at or after the
  // transient, end at the last boundary before the duration.
  const double steps_per_T = T_ / dt;
  const long long first_period = first_measured_period(scene);
  const long long last_period = last_measured_period(scene);
  measure_start_ = std::llround(first_period * steps_per_T);
  measure_end_ = last_period > first_period ? std::llround(last_period * steps_per_T) : measure_start_;
  for (Signal s : scene.record.signals) {
    wanted_[static_cast<int>(s)] = true;
    any_signal_ = true;
    energy_signals_ |= signal_needs_energy(s);
  }
  every_ = std::max(1LL, std::llround(1.0 / (scene.record.sample_rate_Hz * dt)));
  keep_periods_ = scene.stop.when == StopWhen::answer;
  if (any_signal_) {
    const auto expected = static_cast<std::size_t>(total_ / every_ + 2);
    t_.reserve(expected);
    for (int k = 0; k < kSignalCount; ++k)
      if (wanted_[k]) data_[k].reserve(expected);
  }
}

void Recorder::after_step(const System& sys) {
  const long long n = sys.step_index();
  const double t = sys.time();
  if (n > measure_start_ && n <= measure_end_ && !converged_) {
    const std::complex<double> e = std::polar(1.0, -omega_ * t);
    F_.add(sys.forces().F, e);
    G_.add(sys.cavity().zacc, e);
    if (keep_periods_) {
      Fp_.add(sys.forces().F, e);
      Gp_.add(sys.cavity().zacc, e);
    }
  }
  // Period boundaries: exact steps when dt is aligned, otherwise the first step at or after k T.
  long long period = -1;
  if (spp_ > 0) {
    if (n % spp_ == 0) period = n / spp_;
  } else {
    const double dt = sys.dt();
    const auto k_now = static_cast<long long>(std::floor(n * dt / T_ + 1e-9));
    const auto k_prev = static_cast<long long>(std::floor((n - 1) * dt / T_ + 1e-9));
    if (k_now > k_prev) period = k_now;
  }
  if (period >= 0) {
    if (scene_.record.strobe)
      strobe_.push_back({period, t, sys.cavity().z, sys.cavity().zdot, n >= measure_start_ && n <= measure_end_});
    if (n > measure_start_ && n <= measure_end_ && !converged_) {
      if (keep_periods_) {
        const auto f = Fp_.integral(), g = Gp_.integral();
        period_sums_.push_back({f.real(), f.imag(), g.real(), g.imag()});
        Fp_ = {};
        Gp_ = {};
      }
      check_convergence(period);
    }
  }
  if (any_signal_ && n % every_ == 0 && (scene_.record.record_transient || n >= measure_start_)) sample(sys);
}

void Recorder::check_convergence(long long) {
  const Fundamentals f = fundamentals();
  history_.push_back({f.eta, f.mass_ratio});
  const auto& st = scene_.stop;
  if (!st.early_stop) return;
  const auto k = static_cast<long long>(history_.size());
  if (k < st.min_periods || k <= st.window_periods) return;
  // Converged when, over the last window, eta moved by less than tol (absolute) and m/m_p by
  // less than tol relative to its value.
  double eta_lo = 1e300, eta_hi = -1e300, m_lo = 1e300, m_hi = -1e300;
  for (long long i = k - st.window_periods - 1; i < k; ++i) {
    eta_lo = std::min(eta_lo, history_[i][0]); eta_hi = std::max(eta_hi, history_[i][0]);
    m_lo = std::min(m_lo, history_[i][1]); m_hi = std::max(m_hi, history_[i][1]);
  }
  const double m_ref = std::max(std::abs(history_.back()[1]), 1e-12);
  converged_ = (eta_hi - eta_lo) < st.tolerance && (m_hi - m_lo) < st.tolerance * m_ref;
}

Fundamentals Recorder::fundamentals() const {
  const double m_p = scene_.particles.count * scene_.particles.density_kg_per_m3 * 4.0 / 3.0 *
                     std::numbers::pi * std::pow(scene_.particles.radius_m, 3);
  return fundamentals_from(F_.integral(), G_.integral(), scene_.primary.mass_kg, m_p, scene_.gravity_m_per_s2,
                           static_cast<long long>(history_.size()));
}

void Recorder::sample(const System& sys) {
  const auto& g = sys.grains();
  const auto& cav = sys.cavity();
  const double r = sys.material().radius_m;
  t_.push_back(sys.time());
  auto put = [&](Signal s, auto value_fn) {
    if (wanted_[static_cast<int>(s)]) data_[static_cast<int>(s)].push_back(value_fn());
  };
  put(Signal::F, [&] { return sys.forces().F; });
  put(Signal::Gamma, [&] { return cav.zacc; });
  put(Signal::z, [&] { return cav.z; });
  put(Signal::zdot, [&] { return cav.zdot; });
  put(Signal::u, [&] { return sys.u(sys.time()); });
  put(Signal::F_part, [&] { return sys.forces().F_part; });
  put(Signal::floor, [&] { return cav.z; });
  put(Signal::ceiling, [&] { return cav.z + sys.geometry().ceiling_m; });
  put(Signal::grain_top, [&] { return g.size() ? g.x.col(2).maxCoeff() + r : cav.z; });
  put(Signal::grain_bottom, [&] { return g.size() ? g.x.col(2).minCoeff() - r : cav.z; });
  put(Signal::grain_com_z, [&] { return g.size() ? g.x.col(2).mean() : cav.z; });
  put(Signal::kinetic_energy, [&] { return sys.kinetic_energy_grains() + 0.5 * sys.scene().primary.mass_kg * cav.zdot * cav.zdot; });
  put(Signal::dissipated_energy, [&] { return sys.energy().dissipated; });
  put(Signal::energy_residual, [&] {
    const auto& e = sys.energy();
    return e.work_F - (sys.device_energy() - e.E0) - e.dissipated;
  });
}

void Recorder::restore(const State& s, std::vector<double> t, std::array<std::vector<double>, kSignalCount> data, std::vector<StrobeSample> strobe) {
  F_ = s.F;
  G_ = s.G;
  history_ = s.history;
  converged_ = s.converged;
  Fp_ = s.Fp;
  Gp_ = s.Gp;
  period_sums_ = s.period_sums;
  t_ = std::move(t);
  data_ = std::move(data);
  strobe_ = std::move(strobe);
}

}  // namespace gds
