#pragma once
// What a run keeps: the chosen signals at a sampling rate, the fundamentals of eq. (3)-(4)
// accumulated on the fly over whole drive periods after the transient, and stroboscopic
// samples once per period at drive phase 0. The recorder reads the System, never changes it.
#include <array>
#include <complex>
#include <vector>

#include "engine/scene/scene.hpp"
#include "engine/system/system.hpp"

namespace gds {

// Running sums for the fundamental of one signal over n samples at times t_k (eq. 3-4 by the
// rectangle rule, which is exact for a band-limited periodic signal over whole periods). The
// mean is removed so that a constant (the weight M g in F) leaks nothing into the fundamental.
struct FourierSums {
  double sum = 0;              // sum x_k
  std::complex<double> sum_xe; // sum x_k e^{-jwt_k}
  std::complex<double> sum_e;  // sum e^{-jwt_k}
  long long n = 0;
  void add(double x, std::complex<double> e) { sum += x; sum_xe += x * e; sum_e += e; ++n; }
  // (1/nT) Int x e^{-jwt} dt as a complex number; the physical amplitude is 2|.| (§5).
  std::complex<double> integral() const {
    return n == 0 ? std::complex<double>{} : (sum_xe - (sum / static_cast<double>(n)) * sum_e) / static_cast<double>(n);
  }
};

struct Fundamentals {
  double A_F = 0, phi_F = 0;   // N, rad
  double A_G = 0, phi_G = 0;   // m/s^2, rad
  double eta = 0;              // eq. (5)
  double apparent_mass_kg = 0; // eq. (6): m = A_F/A_G - M
  double mass_ratio = 0;       // m / m_p
  double A_G_over_g = 0;
  long long periods = 0;       // whole periods measured
};

// eq. (5)-(6) from the two complex integrals.
Fundamentals fundamentals_from(std::complex<double> F, std::complex<double> G, double M, double m_p, double g, long long periods);

struct StrobeSample {
  long long period = 0;  // drive period index k (t = k T)
  double t = 0, z = 0, zdot = 0;
  bool measured = false;  // inside the measurement window
};

class Recorder {
 public:
  Recorder(const Scene& scene, const System& sys);

  // Called after every driven step.
  void after_step(const System& sys);
  // Whether the measurement asked to end early (StopConfig) and why.
  bool converged() const { return converged_; }
  Fundamentals fundamentals() const;

  const std::vector<double>& time() const { return t_; }
  const std::vector<double>& signal(Signal s) const { return data_[static_cast<int>(s)]; }
  bool has(Signal s) const { return wanted_[static_cast<int>(s)]; }
  const std::vector<StrobeSample>& strobe() const { return strobe_; }
  long long sample_every() const { return every_; }
  long long measure_start_step() const { return measure_start_; }
  long long measure_end_step() const { return measure_end_; }
  long long total_steps() const { return total_; }

  // stop.when = "answer": each measured period's own complex integrals of F and Gamma
  // (re F, im F, re G, im G; eq. 3-4 over that period alone), for the block bootstrap of eta and
  // m/m_p (analysis/answer.hpp). Empty otherwise.
  bool keeps_period_sums() const { return keep_periods_; }
  const std::vector<std::array<double, 4>>& period_sums() const { return period_sums_; }

  // State for checkpoints (the recorder's whole position).
  struct State {
    FourierSums F, G;
    std::vector<std::array<double, 2>> history;  // (eta, m/m_p) at the end of each measured period
    bool converged = false;
    FourierSums Fp, Gp;                               // stop.when = "answer": the current period's
    std::vector<std::array<double, 4>> period_sums;  // and the finished periods' (above)
  };
  State state() const { return {F_, G_, history_, converged_, Fp_, Gp_, period_sums_}; }
  void restore(const State& s, std::vector<double> t, std::array<std::vector<double>, kSignalCount> data, std::vector<StrobeSample> strobe);
  const std::array<std::vector<double>, kSignalCount>& all_signals() const { return data_; }

 private:
  void sample(const System& sys);
  void check_convergence(long long period);

  const Scene& scene_;
  std::array<bool, kSignalCount> wanted_{};
  bool any_signal_ = false, energy_signals_ = false;
  long long every_ = 1, spp_ = 0, measure_start_ = 0, measure_end_ = 0, total_ = 0;
  double T_ = 0, omega_ = 0;
  FourierSums F_, G_;
  bool keep_periods_ = false;
  FourierSums Fp_, Gp_;
  std::vector<std::array<double, 4>> period_sums_;
  std::vector<std::array<double, 2>> history_;
  bool converged_ = false;
  std::vector<double> t_;
  std::array<std::vector<double>, kSignalCount> data_;
  std::vector<StrobeSample> strobe_;
};

bool signal_needs_energy(Signal s);

}  // namespace gds
