#include "engine/system/system.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <type_traits>
#include "engine/lists/pair_filter.hpp"
#include "engine/scene/scene_io.hpp"
#include "engine/system/simd.hpp"


namespace gds {

double effective_dt(const Scene& s) {
  if (!s.time.align_dt_to_period || s.drive.frequency_Hz <= 0) return nominal_dt(s);
  const double T = 1.0 / s.drive.frequency_Hz;
  return T / static_cast<double>(std::max(1LL, std::llround(T / nominal_dt(s))));
}

long long steps_per_period(const Scene& s) {
  if (!s.time.align_dt_to_period || s.drive.frequency_Hz <= 0) return 0;
  const double T = 1.0 / s.drive.frequency_Hz;
  return std::max(1LL, std::llround(T / nominal_dt(s)));
}

Material derive_material(const Scene& s, const CavityGeometry& geo) {
  Material m;
  m.radius_m = s.particles.radius_m;
  m.mass_kg = grain_mass_kg(s);
  m.inertia_kg_m2 = 0.4 * m.mass_kg * m.radius_m * m.radius_m;
  m.contact = contact_parameters(s, geo);
  return m;
}

namespace {
constexpr long kBlock = 8;  // doubles per grain in the blocks of the grains' sums (scatter_to_blocks)
}  // namespace

System::System(const Scene& scene)
    : scene_(scene),
      geo_(build_geometry(scene)),
      mat_(derive_material(scene, geo_)),
      g_(scene.particles.count),
      builder_(geo_, scene.particles.radius_m, scene.neighbor.skin_m),
      dt_(effective_dt(scene)),
      omega_(2.0 * std::numbers::pi * scene.drive.frequency_Hz),
      pair_acc_(kBlock * g_.size(), 0.0),
      pair_rows_(kBlock * g_.size(), 0.0),
      position_rows_(kPositionRow * g_.size(), 0.0) {
  if (scene.time.velocity_estimate == VelocityEstimate::predicted) {
    v_est_.setZero(g_.size(), 3);
    w_est_.setZero(g_.size(), 3);
  }
}

double System::u(double t) const {
  return scene_.drive.mode == DriveMode::spring_mass ? scene_.drive.amplitude_m * std::cos(omega_ * t) : 0.0;
}
double System::udot(double t) const {
  return scene_.drive.mode == DriveMode::spring_mass ? -scene_.drive.amplitude_m * omega_ * std::sin(omega_ * t) : 0.0;
}

double System::equilibrium_z() const {
  const double m_total = scene_.primary.mass_kg + g_.size() * mat_.mass_kg;
  return -m_total * scene_.gravity_m_per_s2 / scene_.primary.stiffness_N_per_m;
}

CavityState System::initial_cavity() const {
  if (scene_.drive.mode == DriveMode::prescribed) return {scene_.drive.amplitude_m, 0.0, 0.0};
  CavityState c{equilibrium_z(), 0.0, 0.0};
  if (scene_.time.start == StartState::rigid_steady_state) {
    // (M + m_p) z'' = K (u - z) + C (u' - z') - (M + m_p) g:  Z = U (K + jwC) / (K - (M+m_p) w^2 + jwC)
    const auto& p = scene_.primary;
    const double m_total = p.mass_kg + g_.size() * mat_.mass_kg, w = omega_;
    const std::complex<double> Z = scene_.drive.amplitude_m * std::complex<double>(p.stiffness_N_per_m, w * p.damping_N_s_per_m) /
                                   std::complex<double>(p.stiffness_N_per_m - m_total * w * w, w * p.damping_N_s_per_m);
    c.z += Z.real();
    c.zdot = -w * Z.imag();
  }
  return c;
}

void System::prescribe_cavity(double t) {
  const double Z = scene_.drive.amplitude_m, c = std::cos(omega_ * t), s = std::sin(omega_ * t);
  cav_.z = Z * c;
  cav_.zdot = -Z * omega_ * s;
  cav_.zacc = -Z * omega_ * omega_ * c;
}

// eq. (2) in spring-mass mode; in prescribed mode the force that moves the cavity of mass M on
// its prescribed path, F = M z'' + M g - F_part (eq. 1 solved for F), so eq. (3)-(6) still apply.
double System::cavity_force(double zdot_est) const {
  const auto& p = scene_.primary;
  if (motion_ == CavityMotion::spring_mass)
    return p.stiffness_N_per_m * (u(t_) - cav_.z) + p.damping_N_s_per_m * (udot(t_) - zdot_est);
  if (motion_ == CavityMotion::prescribed)
    return p.mass_kg * (cav_.zacc + scene_.gravity_m_per_s2) - last_.F_part;
  return 0.0;
}

void System::rebuild_neighbors() {
  rebuild_outer_lists();
  refine_near_lists();
}

void System::rebuild_outer_lists() {
  builder_.build(g_.x, cav_.z, lists_);
  outer_moved_ = {};
  ++rebuilds_;
}

void System::pack_positions() {
  pack_position_rows(g_.size(), g_.x.col(0).data(), g_.x.col(1).data(), g_.x.col(2).data(), position_rows_.data());
}

void System::refine_near_pairs(double skin) {
  near_pair_skin_ = skin;
  pack_positions();
  builder_.refine_pairs(position_rows_.data(), lists_, skin, near_);
  near_moved_.pair = 0;
}

void System::refine_near_surfaces(double skin) {
  near_surface_skin_ = skin;
  builder_.refine_surfaces(g_.x, cav_.z, lists_, skin, near_);
  near_moved_.surface = 0;
}

namespace {
// A near list's skin follows the grains' speeds: wide enough to last about this many steps at the
// present rate of its bound (eq. 8: 2 per step of `pair` for the pairs, `surface` for the
// surfaces), never wider than neighbor.inner_skin, never narrower than
// kMinNearSkin_r grain radii. In a resting packing (grains creep by nanometres per step) the
// near lists then hold little more than the touching pairs, and the contact law runs on them
// without first sorting out the pairs that do not touch; in a fluidised bed the skin is
// neighbor.inner_skin as before. Which pairs a list holds beyond the touching ones does not
// change a result (the forces of a pair that does not touch are exactly zero).
constexpr double kNearListSteps = 20;
constexpr double kMinNearSkin_r = 1e-3;
}  // namespace

void System::refresh() {
  finish_kick();
  // the cavity where it is now before the lists are built in its frame (a prescribed cavity may
  // have been elsewhere: a continued point at another amplitude, a motion just switched on)
  if (motion_ == CavityMotion::prescribed) prescribe_cavity(t_);
  rebuild_neighbors();
  compute_forces<true>(g_.v, g_.w, cav_.zdot);
  last_.F = cavity_force(cav_.zdot);
  if (motion_ == CavityMotion::spring_mass)
    cav_.zacc = (last_.F - scene_.primary.mass_kg * scene_.gravity_m_per_s2 + last_.F_part) / scene_.primary.mass_kg;
  energy_.power_F = last_.F * cav_.zdot;
  energy_.power_D = last_.dissipation_W;
}

double System::kick_primary_velocity(double dv) {
  const double before = cav_.zdot;
  cav_.zdot = before + dv;
  const double d = cav_.zdot - before;
  // What the next step takes from the last force evaluation must follow the new z'. The step
  // begins with a half kick by zacc (and, with predicted velocities, estimates z' with it), so
  // zacc and the F behind it are updated here. F (eq. 2) depends on z' only through the dashpot,
  // linearly: C (u' - z'_est) moves by exactly -C d, whichever estimate z'_est the step used.
  // Re-evaluating all forces instead (System::refresh) would evaluate them with the end-of-step
  // velocities, not the half-step/predicted estimate the main run used: the twin would then
  // differ from the main run even for d = 0, by a kick of its own of order dt that grows like
  // the perturbation. The contact forces' damping sees the cavity's velocity too (a grain on the
  // floor feels gamma_n sqrt(a) (v - z')); they take the new z' at the next evaluation, half a
  // step later: an impulse error of (dt/2) gamma_n sqrt(a) d per wall contact, ~2e-7 s*kg/s * d
  // at dt = 1e-6 s for a grain under a few grain weights (a ~ 1e-8 m), against the kick M d
  // itself (2.37 kg * d). With d = 0 nothing changes at all.
  const double dF = -scene_.primary.damping_N_s_per_m * d;
  last_.F += dF;
  cav_.zacc += dF / scene_.primary.mass_kg;
  // The kick puts energy in by hand, not through F: book it as initial energy, so that the
  // residual of §6 stays the integration error.
  energy_.E0 += 0.5 * scene_.primary.mass_kg * (cav_.zdot * cav_.zdot - before * before);
  energy_.power_F = last_.F * cav_.zdot;
  return d;
}

void System::step(bool track_energy) {
  step_leaving_kick(track_energy);
  finish_kick();
}

void System::step_leaving_kick(bool track_energy) {
  const double h = 0.5 * dt_, g = scene_.gravity_m_per_s2;
  const double inv_m = 1.0 / mat_.mass_kg, inv_I = 1.0 / mat_.inertia_kg_m2;
  const bool predicted = scene_.time.velocity_estimate == VelocityEstimate::predicted;

  // Half kick with the forces of the last evaluation, drift and (predicted) the end-of-step
  // velocity estimates; one pass over the grains.
  // It returns this step's displacement bounds of eq. (8), from the drift velocities.
  const double zdot_drift = motion_ == CavityMotion::held ? 0.0 : (motion_ == CavityMotion::spring_mass ? cav_.zdot + h * cav_.zacc : cav_.zdot);
  DisplacementBound moved = kick_drift(h, inv_m, inv_I, g, zdot_drift, predicted);
  if (motion_ == CavityMotion::spring_mass) {
    cav_.zdot += h * cav_.zacc;
    cav_.z += dt_ * cav_.zdot;
  }
  t_ += dt_;
  ++step_;
  if (motion_ == CavityMotion::prescribed) {
    prescribe_cavity(t_);
    // the cavity's velocity changed during the step: widen the surfaces' bound by the change
    moved.surface += std::abs(cav_.zdot - zdot_drift) * dt_;
  }
  // The lists of eq. (8): the outer ones rebuilt, the near pairs and surfaces refined, each when
  // a grain may have reached its skin. A refine picks its skin from this step's bound.
  outer_moved_.pair += moved.pair;
  outer_moved_.surface += moved.surface;
  near_moved_.pair += moved.pair;
  near_moved_.surface += moved.surface;
  const double outer_skin = scene_.neighbor.skin_m, widest = scene_.neighbor.inner_skin_m;
  const bool rebuild = 2.0 * outer_moved_.pair > outer_skin || outer_moved_.surface > outer_skin;
  // (reach > 0 is false for a NaN speed: the widest skin; the watchdogs report the NaN)
  auto skin_for = [&](double reach) { return reach > 0 ? std::clamp(kNearListSteps * reach, std::min(kMinNearSkin_r * mat_.radius_m, widest), widest) : widest; };
  if (rebuild) rebuild_outer_lists();
  if (rebuild || 2.0 * near_moved_.pair > near_pair_skin_) refine_near_pairs(skin_for(2.0 * moved.pair));
  if (rebuild || near_moved_.surface > near_surface_skin_) refine_near_surfaces(skin_for(moved.surface));

  // Forces at the new positions, with the half-step or the predicted end-of-step velocities.
  double zdot_est = cav_.zdot;
  const SoA3* v = &g_.v;
  const SoA3* w = &g_.w;
  if (predicted) {  // v_est_, w_est_ were filled by kick_drift
    v = &v_est_;
    w = &w_est_;
    if (motion_ == CavityMotion::spring_mass) zdot_est += h * cav_.zacc;
  }
  if (track_energy) compute_forces<true>(*v, *w, zdot_est);
  else compute_forces<false>(*v, *w, zdot_est);
  last_.F = cavity_force(zdot_est);
  if (motion_ == CavityMotion::spring_mass)
    cav_.zacc = (last_.F - scene_.primary.mass_kg * g + last_.F_part) / scene_.primary.mass_kg;

  // Second half kick: the primary mass's now; the grains' is left pending (kick_pending_), for
  // the first pass of the next step or for finish_kick.
  kick_pending_ = true;
  if (motion_ == CavityMotion::spring_mass) cav_.zdot += h * cav_.zacc;

  if (track_energy) {  // trapezoid rule for Int F z' dt and Int D dt (§6)
    const double pF = last_.F * cav_.zdot;
    energy_.work_F += h * (energy_.power_F + pF);
    energy_.dissipated += h * (energy_.power_D + last_.dissipation_W);
    energy_.power_F = pF;
    energy_.power_D = last_.dissipation_W;
  }
}

namespace {

// The integration loops over one Cartesian component: plain arrays with restrict-qualified
// parameters, so the compiler vectorises them.
// The half kick of §4 on one component, v + h f/m - dv and w + h tau/I (dv = h g on z), written
// once for both half kicks of a step.
inline double kicked_v(double v, double f, double kv, double dv) { return v + (kv * f - dv); }
inline double kicked_w(double w, double tau, double kw) { return w + kw * tau; }

GDS_SIMD_CLONES
void kick_component(long n, double* __restrict v, double* __restrict w, const double* __restrict f, const double* __restrict tau,
                    double kv, double kw, double dv) {
  for (long i = 0; i < n; ++i) {
    v[i] = kicked_v(v[i], f[i], kv, dv);
    w[i] = kicked_w(w[i], tau[i], kw);
  }
}

// The first pass of a step over one component (§4), in one sweep of the arrays instead of three:
// the half kick with the last forces, v += kv f - dv and w += kw tau; the drift x += dt v; with
// kPredict the end-of-step estimates ve = (v + kv f) - dv and we = w + kw tau (VelocityEstimate::
// predicted; x - 0.0 is x, so the horizontal components are exact too). Each value is computed by
// the same operations in the same order as in separate loops, so the results are the same bit for
// bit. f and tau are cleared once read, for this step's sums (forces_cleared_; in place of a
// memset before the pair forces: fluidised cone, 6.92 -> 6.66 ns per grain-step, with the sweeps
// aligned to cache lines; unaligned, the force loops' scalar loads of f had waited on these stores).
// The clearing stays in the loop (no-tree-loop-distribute-patterns): GCC would otherwise split it
// off into two memset calls per component, 2 % of a fluidised step slower.
// With kPending, the last step's second half kick (the same forces) comes first, in the same
// sweep: v = (v + (kv f - dv)) + (kv f - dv), the two kicks' operations in their order.
template <bool kPredict, bool kPending>
GDS_SIMD_CLONES __attribute__((optimize("no-tree-loop-distribute-patterns"))) void kick_drift_component(
    long n, double* __restrict x, double* __restrict v, double* __restrict w, double* __restrict f, double* __restrict tau,
    double* __restrict ve, double* __restrict we, double kv, double kw, double dv, double dt) {
  for (long i = 0; i < n; ++i) {
    const double fi = f[i], ti = tau[i];
    f[i] = 0.0;
    tau[i] = 0.0;
    double v0 = v[i], w0 = w[i];
    if constexpr (kPending) {
      v0 = kicked_v(v0, fi, kv, dv);
      w0 = kicked_w(w0, ti, kw);
    }
    const double vi = kicked_v(v0, fi, kv, dv), wi = kicked_w(w0, ti, kw);
    v[i] = vi;
    w[i] = wi;
    x[i] += dt * vi;
    if constexpr (kPredict) {
      ve[i] = (vi + kv * fi) - dv;
      we[i] = wi + kw * ti;
    }
  }
}

// The grains before p's first 64-byte boundary (at most n). The build puts Eigen's arrays on 64-byte
// boundaries (cmake/GdsweepDependencies.cmake), so column c of every grain array starts at the
// same offset within a cache line: a sweep that does these grains first meets all its later
// vector loads and stores within one line each (one across two costs two; the bare sweep over
// 250 grains measured 1.6x slower unaligned). Only the speed depends on it.
inline long until_cache_line(const double* p, long n) {
  const auto h = static_cast<long>(((64 - (reinterpret_cast<std::uintptr_t>(p) & 63u)) & 63u) / sizeof(double));
  return std::min(h, n);
}

// kick_drift_component over n grains, the first until_cache_line(x) of them apart (the same
// operations on each grain).
template <bool kPredict, bool kPending>
void kick_drift_sweep(long n, double* x, double* v, double* w, double* f, double* tau, double* ve, double* we, double kv,
                      double kw, double dv, double dt) {
  const long h = until_cache_line(x, n);
  kick_drift_component<kPredict, kPending>(h, x, v, w, f, tau, ve, we, kv, kw, dv, dt);
  kick_drift_component<kPredict, kPending>(n - h, x + h, v + h, w + h, f + h, tau + h, kPredict ? ve + h : nullptr,
                                           kPredict ? we + h : nullptr, kv, kw, dv, dt);
}

// The sweeps above are instantiated for each (kPredict, kPending): calls sweep(kPredict, kPending)
// with the two flags as std::bool_constant, so that each call site names its sweep once.
template <class Sweep>
auto with_sweep_flags(bool predict, bool pending, Sweep&& sweep) {
  if (predict) return pending ? sweep(std::true_type{}, std::true_type{}) : sweep(std::true_type{}, std::false_type{});
  return pending ? sweep(std::false_type{}, std::true_type{}) : sweep(std::false_type{}, std::false_type{});
}

// The speeds behind eq. (8), over the grains' drift velocities: the largest |v - z' e_z|^2 (relative
// to the cavity), the largest v_x^2 + v_y^2, and the range of v_z. A NaN speed is skipped (the
// watchdogs report it); when every v_z is NaN the range is -inf and the pair bound infinite (the
// lists are then rebuilt at every step until the watchdogs stop the run).
struct SpeedExtent {
  double cavity2 = 0, horizontal2 = 0;
  double vz_max = -std::numeric_limits<double>::infinity(), vz_min = std::numeric_limits<double>::infinity();
};

// The extents of two sets of grains together (maxima and minima: the order does not matter).
SpeedExtent merged(SpeedExtent a, const SpeedExtent& b) {
  a.cavity2 = std::max(a.cavity2, b.cavity2);
  a.horizontal2 = std::max(a.horizontal2, b.horizontal2);
  a.vz_max = std::max(a.vz_max, b.vz_max);
  a.vz_min = std::min(a.vz_min, b.vz_min);
  return a;
}

// The step's bounds of eq. (8) from the extents: relative to the cavity, and relative to the
// common velocity u = (0, 0, (max v_z + min v_z) / 2), for which every grain's
// |v - u|^2 <= max (v_x^2 + v_y^2) + ((max v_z - min v_z) / 2)^2.
DisplacementBound step_bound(const SpeedExtent& e, double dt) {
  const double half_range = 0.5 * (e.vz_max - e.vz_min);
  return {dt * std::sqrt(e.horizontal2 + half_range * half_range), dt * std::sqrt(e.cavity2)};
}

SpeedExtent speed_extent(long n, const double* __restrict vx, const double* __restrict vy, const double* __restrict vz, double zdot);

#if GDS_HAVE_AVX512
GDS_AVX512_DIAGNOSTICS_PUSH
// The vertical component's sweep of kick_drift_component (same operations, same order) with
// speed_extent folded in: the horizontal velocities were just written by the sweeps of x and y, and
// the new vertical one is in a register, so the separate pass over the three columns goes.
template <bool kPredict, bool kPending>
__attribute__((target("avx512f"))) SpeedExtent kick_drift_z_speed_extent_avx512(long n, double* __restrict x, double* __restrict v, double* __restrict w,
                                                                         double* __restrict f, double* __restrict tau,
                                                                         double* __restrict ve, double* __restrict we, double kv, double kw,
                                                                         double dv, double dt, const double* __restrict vx,
                                                                         const double* __restrict vy, double zdot) {
  const __m512d KV = _mm512_set1_pd(kv), KW = _mm512_set1_pd(kw), DV = _mm512_set1_pd(dv), DT = _mm512_set1_pd(dt), ZD = _mm512_set1_pd(zdot);
  __m512d m0 = _mm512_setzero_pd(), mh = _mm512_setzero_pd();
  __m512d hi = _mm512_set1_pd(-std::numeric_limits<double>::infinity()), lo = _mm512_set1_pd(std::numeric_limits<double>::infinity());
  // the grains before the first cache-line boundary by the scalar loops (until_cache_line)
  long i = until_cache_line(x, n);
  kick_drift_component<kPredict, kPending>(i, x, v, w, f, tau, ve, we, kv, kw, dv, dt);
  const SpeedExtent head = speed_extent(i, vx, vy, v, zdot);
  for (; i + 8 <= n; i += 8) {
    const __m512d fi = _mm512_loadu_pd(f + i), ti = _mm512_loadu_pd(tau + i);
    _mm512_storeu_pd(f + i, _mm512_setzero_pd());
    _mm512_storeu_pd(tau + i, _mm512_setzero_pd());
    const __m512d kf = _mm512_sub_pd(_mm512_mul_pd(KV, fi), DV), kt = _mm512_mul_pd(KW, ti);  // kv f - dv, kw tau
    __m512d v0 = _mm512_loadu_pd(v + i), w0 = _mm512_loadu_pd(w + i);
    if constexpr (kPending) {
      v0 = _mm512_add_pd(v0, kf);
      w0 = _mm512_add_pd(w0, kt);
    }
    const __m512d vi = _mm512_add_pd(v0, kf), wi = _mm512_add_pd(w0, kt);
    _mm512_storeu_pd(v + i, vi);
    _mm512_storeu_pd(w + i, wi);
    _mm512_storeu_pd(x + i, _mm512_add_pd(_mm512_loadu_pd(x + i), _mm512_mul_pd(DT, vi)));
    if constexpr (kPredict) {
      _mm512_storeu_pd(ve + i, _mm512_sub_pd(_mm512_add_pd(vi, _mm512_mul_pd(KV, fi)), DV));
      _mm512_storeu_pd(we + i, _mm512_add_pd(wi, kt));
    }
    const __m512d hx = _mm512_loadu_pd(vx + i), hy = _mm512_loadu_pd(vy + i), rz = _mm512_sub_pd(vi, ZD);
    const __m512d h2 = _mm512_add_pd(_mm512_mul_pd(hx, hx), _mm512_mul_pd(hy, hy));
    m0 = _mm512_max_pd(_mm512_add_pd(h2, _mm512_mul_pd(rz, rz)), m0);  // (max_pd(a, b) is b where a is NaN)
    mh = _mm512_max_pd(h2, mh);
    hi = _mm512_max_pd(vi, hi);
    lo = _mm512_min_pd(vi, lo);
  }
  // the last n % 8 grains: the same sweep and the same maximum, by the scalar loops
  kick_drift_component<kPredict, kPending>(n - i, x + i, v + i, w + i, f + i, tau + i, kPredict ? ve + i : nullptr,
                                           kPredict ? we + i : nullptr, kv, kw, dv, dt);
  // the maxima are free of NaN (a NaN speed is skipped, as in speed_extent); they do not depend
  // on the order, so the result is speed_extent's
  SpeedExtent body;
  body.cavity2 = _mm512_reduce_max_pd(m0);
  body.horizontal2 = _mm512_reduce_max_pd(mh);
  body.vz_max = _mm512_reduce_max_pd(hi);
  body.vz_min = _mm512_reduce_min_pd(lo);
  return merged(merged(head, body), speed_extent(n - i, vx + i, vy + i, v + i, zdot));
}

GDS_AVX512_DIAGNOSTICS_POP
#endif

// The extents of SpeedExtent, each maximum folded as m = s > m ? s : m (a NaN is skipped).
// Written so, the scalar loop carries its maximum from one grain to the next through a compare
// and a move between register files, ~10 cycles a grain, once the largest single cost of a step
// in a fluidised bed; _mm_max_pd(s, m) / _mm_min_pd(s, m) are those same expressions per lane,
// with two lanes in each of two independent accumulators. Maxima and minima do not depend on
// the order, so the result is the same. Where the CPU has AVX-512F the vertical sweep finds them
// on the way instead (kick_drift_z_speed_extent_avx512).
SpeedExtent speed_extent(long n, const double* __restrict vx, const double* __restrict vy, const double* __restrict vz, double zdot) {
  SpeedExtent e;
  long i = 0;
#if defined(__SSE2__)
  __m128d m[2] = {_mm_setzero_pd(), _mm_setzero_pd()}, mh[2] = {m[0], m[0]};
  __m128d hi[2] = {_mm_set1_pd(e.vz_max), _mm_set1_pd(e.vz_max)}, lo[2] = {_mm_set1_pd(e.vz_min), _mm_set1_pd(e.vz_min)};
  const __m128d zd = _mm_set1_pd(zdot);
  for (; i + 4 <= n; i += 4)
    for (int a = 0; a < 2; ++a) {
      const long k = i + 2 * a;
      const __m128d x = _mm_loadu_pd(vx + k), y = _mm_loadu_pd(vy + k), z = _mm_loadu_pd(vz + k), rz = _mm_sub_pd(z, zd);
      const __m128d h2 = _mm_add_pd(_mm_mul_pd(x, x), _mm_mul_pd(y, y));
      m[a] = _mm_max_pd(_mm_add_pd(h2, _mm_mul_pd(rz, rz)), m[a]);
      mh[a] = _mm_max_pd(h2, mh[a]);
      hi[a] = _mm_max_pd(z, hi[a]);
      lo[a] = _mm_min_pd(z, lo[a]);
    }
  alignas(16) double lanes[4][4];
  for (int a = 0; a < 2; ++a) {
    _mm_store_pd(lanes[0] + 2 * a, m[a]);
    _mm_store_pd(lanes[1] + 2 * a, mh[a]);
    _mm_store_pd(lanes[2] + 2 * a, hi[a]);
    _mm_store_pd(lanes[3] + 2 * a, lo[a]);
  }
  for (int l = 0; l < 4; ++l) {
    e.cavity2 = lanes[0][l] > e.cavity2 ? lanes[0][l] : e.cavity2;
    e.horizontal2 = lanes[1][l] > e.horizontal2 ? lanes[1][l] : e.horizontal2;
    e.vz_max = lanes[2][l] > e.vz_max ? lanes[2][l] : e.vz_max;
    e.vz_min = lanes[3][l] < e.vz_min ? lanes[3][l] : e.vz_min;
  }
#endif
  for (; i < n; ++i) {
    const double rz = vz[i] - zdot;
    const double h2 = vx[i] * vx[i] + vy[i] * vy[i];
    const double s = h2 + rz * rz;
    e.cavity2 = s > e.cavity2 ? s : e.cavity2;
    e.horizontal2 = h2 > e.horizontal2 ? h2 : e.horizontal2;
    e.vz_max = vz[i] > e.vz_max ? vz[i] : e.vz_max;
    e.vz_min = vz[i] < e.vz_min ? vz[i] : e.vz_min;
  }
  return e;
}

}  // namespace

// v += h f/m - h g e_z, w += h tau/I, x += dt v, with `predict` the end-of-step estimates
// v + h f/m - h g e_z and w + h tau/I; returns the step's displacement bounds (eq. 8).
DisplacementBound System::kick_drift(double h, double inv_m, double inv_I, double g, double zdot, bool predict) {
  const long n = g_.size();
  for (int c = 0; c < 3; ++c) {
    double* x = g_.x.col(c).data();
    double* v = g_.v.col(c).data();
    double* w = g_.w.col(c).data();
    double* f = g_.f.col(c).data();
    double* tau = g_.tau.col(c).data();
    const double dv = c == 2 ? h * g : 0.0, kv = h * inv_m, kw = h * inv_I;
    double* ve = predict ? v_est_.col(c).data() : nullptr;
    double* we = predict ? w_est_.col(c).data() : nullptr;
#if GDS_HAVE_AVX512
    if (c == 2 && cpu_has_avx512f()) {  // the last sweep also finds the speeds' extents
      const double* vx = g_.v.col(0).data();
      const double* vy = g_.v.col(1).data();
      const SpeedExtent m = with_sweep_flags(predict, kick_pending_, [&](auto kPredict, auto kPending) {
        return kick_drift_z_speed_extent_avx512<decltype(kPredict)::value, decltype(kPending)::value>(n, x, v, w, f, tau, ve, we, kv,
                                                                                                      kw, dv, dt_, vx, vy, zdot);
      });
      kick_pending_ = false;
      forces_cleared_ = true;
      return step_bound(m, dt_);
    }
#endif
    with_sweep_flags(predict, kick_pending_, [&](auto kPredict, auto kPending) {
      kick_drift_sweep<decltype(kPredict)::value, decltype(kPending)::value>(n, x, v, w, f, tau, ve, we, kv, kw, dv, dt_);
    });
  }
  kick_pending_ = false;
  forces_cleared_ = true;
  return step_bound(speed_extent(n, g_.v.col(0).data(), g_.v.col(1).data(), g_.v.col(2).data(), zdot), dt_);
}

void System::finish_kick() const {
  if (!kick_pending_) return;
  const double h = 0.5 * dt_;
  kick(h, 1.0 / mat_.mass_kg, 1.0 / mat_.inertia_kg_m2, scene_.gravity_m_per_s2);
  kick_pending_ = false;
}

void System::kick(double h, double inv_m, double inv_I, double g) const {
  const long n = g_.size();
  for (int c = 0; c < 3; ++c)
    kick_component(n, g_.v.col(c).data(), g_.w.col(c).data(), g_.f.col(c).data(), g_.tau.col(c).data(), h * inv_m, h * inv_I,
                   c == 2 ? h * g : 0.0);
}

template <bool kEnergy>
void System::compute_forces(const SoA3& v, const SoA3& w, double zdot) {
  acc_Fpart_ = acc_D_ = acc_overlap_ = 0;
  grain_pair_forces<kEnergy>(v, w);      // the grains' sums start with the pair forces
  boundary_forces<kEnergy>(v, w, zdot);  // and go on with the cavity's contacts
  finish_grain_sums();
  last_.F_part = acc_Fpart_;
  last_.dissipation_W = kEnergy ? acc_D_ : 0.0;
  last_.max_overlap_m = acc_overlap_;
}

bool System::block_rows_supported() { return cpu_has_avx512f(); }

void System::evaluate_forces() {
  finish_kick();
  compute_forces<true>(g_.v, g_.w, cav_.zdot);
}

void System::evaluate_pair_forces() {
  finish_kick();
  grain_pair_forces<true>(g_.v, g_.w);
  finish_grain_sums();
}

void System::evaluate_boundary_forces() {
  finish_kick();
  g_.f.setZero();
  g_.tau.setZero();
  boundary_forces<true>(g_.v, g_.w, cav_.zdot);
}

namespace {

// Pass 2: the contact law (§3) on n pairs (the near list, or its touching pairs) of equal grains of radius r.
// pair_law is the law on one pair, from its geometry: d = x_i - x_j, u = v_i - v_j, s = w_i + w_j.
// A pair that does not touch (|d|^2 >= 4 r^2, the test of the force loop) gets overlap 0, and
// the law then gives exactly zero force, torque and power, which pass 3 adds without changing any
// sum. No iteration depends on another and there is no branch, so the loops vectorise and the CPU
// overlaps the square roots and divisions of successive contacts. Out: F (on i), T (torque, the
// same on i and on j), A (overlap, 0 if not touching), P (dissipated power).
struct PairResult {
  double fx, fy, fz, tx, ty, tz, a, p;
};
inline PairResult pair_law(double dx, double dy, double dz, double ux, double uy, double uz, double sx, double sy, double sz,
                           double r, double k, const ContactLaw& law) {
  const double d2 = dx * dx + dy * dy + dz * dz;
  const double dist = std::sqrt(d2);
  const double inv = 1.0 / dist;
  const double nx = dx * inv, ny = dy * inv, nz = dz * inv;  // unit normal from j to i
  const double a = d2 < 4.0 * r * r ? 2.0 * r - dist : 0.0;
  // v = v_i - v_j - (r w_i + r w_j) x n  (contact-point velocities, rotation included)
  const double vx = ux - r * (sy * nz - sz * ny);
  const double vy = uy - r * (sz * nx - sx * nz);
  const double vz = uz - r * (sx * ny - sy * nx);
  const ScalarForce f = contact_law_scalar(law, k, a, nx, ny, nz, vx, vy, vz);
  const double mx = -r * nx, my = -r * ny, mz = -r * nz;  // torque (-r n) x F_t
  return {f.fx, f.fy, f.fz, my * f.tz - mz * f.ty, mz * f.tx - mx * f.tz, mx * f.ty - my * f.tx, a, f.dissipation_W};
}

inline void store_pair(std::size_t q, const PairResult& c, double* __restrict const* out) {
  out[0][q] = c.fx; out[1][q] = c.fy; out[2][q] = c.fz;
  out[3][q] = c.tx; out[4][q] = c.ty; out[5][q] = c.tz;
  out[6][q] = c.a; out[7][q] = c.p;
}

// The law reading the grains' state through the pair indices (gathers).
GDS_SIMD_CLONES
void pair_contact_law(std::size_t n, double r, double k, const ContactLaw law, const int* __restrict pi, const int* __restrict pj,
                      const double* __restrict x0, const double* __restrict x1, const double* __restrict x2,
                      const double* __restrict v0, const double* __restrict v1, const double* __restrict v2,
                      const double* __restrict w0, const double* __restrict w1, const double* __restrict w2,
                      double* __restrict Fx, double* __restrict Fy, double* __restrict Fz, double* __restrict Tx,
                      double* __restrict Ty, double* __restrict Tz, double* __restrict A, double* __restrict P) {
  double* __restrict const out[8] = {Fx, Fy, Fz, Tx, Ty, Tz, A, P};
  for (std::size_t q = 0; q < n; ++q) {
    const int i = pi[q], j = pj[q];
    store_pair(q, pair_law(x0[i] - x0[j], x1[i] - x1[j], x2[i] - x2[j], v0[i] - v0[j], v1[i] - v1[j], v2[i] - v2[j], w0[i] + w0[j],
                           w1[i] + w1[j], w2[i] + w2[j], r, k, law),
               out);
  }
}

// The same law with the geometry already in columns (pair_geometry_rows_avx512: d, u, s_x, s_y),
// s_z still gathered.
GDS_SIMD_CLONES
void pair_contact_law_columns(std::size_t n, double r, double k, const ContactLaw law, const int* __restrict pi,
                              const int* __restrict pj, const double* __restrict dx, const double* __restrict dy,
                              const double* __restrict dz, const double* __restrict ux, const double* __restrict uy,
                              const double* __restrict uz, const double* __restrict sx, const double* __restrict sy,
                              const double* __restrict w2, double* __restrict Fx, double* __restrict Fy, double* __restrict Fz,
                              double* __restrict Tx, double* __restrict Ty, double* __restrict Tz, double* __restrict A,
                              double* __restrict P) {
  double* __restrict const out[8] = {Fx, Fy, Fz, Tx, Ty, Tz, A, P};
  for (std::size_t q = 0; q < n; ++q)
    store_pair(q, pair_law(dx[q], dy[q], dz[q], ux[q], uy[q], uz[q], sx[q], sy[q], w2[pi[q]] + w2[pj[q]], r, k, law), out);
}

// Pass 3: adds the contacts' forces and torques to the grains in contact order (the order fixes
// the round-off). The pairs come sorted by i, with j > i: grain i's sums stay in registers over
// its run of contacts, which does the same additions in the same order as adding to memory.
// Written three times, for places of the sums that give the same numbers:
// - scatter_to_arrays: the six arrays of f and tau;
// - scatter_to_blocks: one 64-byte block per grain (force 0-2, torque 3-5, 2 unused), copied into
//   f and tau after. With one pointer and fixed offsets the loop has registers enough; with six
//   destination arrays besides its eight sources GCC reloads the pointers from the stack for
//   every contact. Used when the contacts outnumber the grains (resting packing: 6-8 % of a step);
//   in a fluidised bed clearing and copying the blocks costs more than it saves (measured with a
//   plain copy: +1.5-2 ns on a 4 ns particle-step). One template for both compiled 25 % slower (GCC paired the block
//   updates into 16-byte moves that the next contact's loads of the same block then wait on).
// - scatter_rows_avx512: the same blocks, a whole row per contact, where the CPU has AVX-512F
//   (below); the choice in dense beds on such CPUs.
template <bool kEnergy>
void scatter_to_arrays(std::size_t nt, const int* __restrict ti, const int* __restrict tj, const double* __restrict Fx,
                       const double* __restrict Fy, const double* __restrict Fz, const double* __restrict Tx,
                       const double* __restrict Ty, const double* __restrict Tz, const double* __restrict A,
                       const double* __restrict P, double* __restrict f0, double* __restrict f1, double* __restrict f2,
                       double* __restrict t0, double* __restrict t1, double* __restrict t2, double& D, double& amax,
                       std::size_t& touching) {
  std::size_t q = 0;
  while (q < nt) {
    const int i = ti[q];
    double fx = f0[i], fy = f1[i], fz = f2[i], tx = t0[i], ty = t1[i], tz = t2[i];
    do {
      const int j = tj[q];
      fx += Fx[q]; fy += Fy[q]; fz += Fz[q];
      tx += Tx[q]; ty += Ty[q]; tz += Tz[q];
      f0[j] -= Fx[q]; f1[j] -= Fy[q]; f2[j] -= Fz[q];
      t0[j] += Tx[q]; t1[j] += Ty[q]; t2[j] += Tz[q];
      amax = std::max(amax, A[q]);
      touching += A[q] > 0.0 ? 1 : 0;
      if constexpr (kEnergy) D += P[q];
    } while (++q < nt && ti[q] == i);
    f0[i] = fx; f1[i] = fy; f2[i] = fz;
    t0[i] = tx; t1[i] = ty; t2[i] = tz;
  }
}

template <bool kEnergy>
void scatter_to_blocks(std::size_t nt, const int* __restrict ti, const int* __restrict tj, const double* __restrict Fx,
                       const double* __restrict Fy, const double* __restrict Fz, const double* __restrict Tx,
                       const double* __restrict Ty, const double* __restrict Tz, const double* __restrict A,
                       const double* __restrict P, double* __restrict acc, double& D, double& amax, std::size_t& touching) {
  std::size_t q = 0;
  while (q < nt) {
    const int i = ti[q];
    double* a = acc + kBlock * i;
    double fx = a[0], fy = a[1], fz = a[2], tx = a[3], ty = a[4], tz = a[5];
    do {
      double* b = acc + kBlock * tj[q];
      fx += Fx[q]; fy += Fy[q]; fz += Fz[q];
      tx += Tx[q]; ty += Ty[q]; tz += Tz[q];
      b[0] -= Fx[q]; b[1] -= Fy[q]; b[2] -= Fz[q];
      b[3] += Tx[q]; b[4] += Ty[q]; b[5] += Tz[q];
      amax = std::max(amax, A[q]);
      touching += A[q] > 0.0 ? 1 : 0;
      if constexpr (kEnergy) D += P[q];
    } while (++q < nt && ti[q] == i);
    a[0] = fx; a[1] = fy; a[2] = fz;
    a[3] = tx; a[4] = ty; a[5] = tz;
  }
}

#if GDS_HAVE_AVX512
// scatter_to_blocks with one 8-wide register per contact (GrainSums::block_rows): the contacts'
// six force and torque columns, eight contacts at a time, transposed into rows (force 0-2, torque
// 3-5, 0, 0); grain i's run adds its rows to one register, and grain j's block takes the row with
// the force negated in one load, add and store. Lane by lane these are the additions of
// scatter_to_blocks in the same order (b - F is b + (-F) in IEEE arithmetic, and the unused lanes
// stay 0 + 0 = 0), so the sums are the same bit for bit. The power is summed contact by contact as
// there (its order fixes its round-off); the overlap maximum and the touching count, which do not
// depend on the order, eight contacts at a time. With move_grain_blocks_avx512 this takes the
// resting packing from 22.0 to 20.4 ns per particle-step, and with the energy account from 25.0 to
// 20.8 (bench_engine regime/resting_packing, alternating with the scalar build): the scalar loop's
// six stores per contact into the block of j, beside seven running totals, had become the bound.
// Tried and slower: adding each row to grain i's block in memory instead of a register (the next
// contact of i then waits on the store), masked stores of the six lanes (the next load of the same
// block waits), and the same rows for the cavity's contacts (no change: in the flat resting packing,
// and in the cone bed of regime/barely_lifted/cone, boundary_forces 6.5 -> 6.3 % of the samples).
GDS_AVX512_DIAGNOSTICS_PUSH
// out[k] lane l = in[l] lane k.
__attribute__((target("avx512f"))) inline void transpose8(const __m512d c[8], __m512d row[8]) {
  __m512d t[8], u[8];
  for (int k = 0; k < 4; ++k) {  // 8 x 8 transpose in three rounds of shuffles
    t[2 * k] = _mm512_unpacklo_pd(c[2 * k], c[2 * k + 1]);
    t[2 * k + 1] = _mm512_unpackhi_pd(c[2 * k], c[2 * k + 1]);
  }
  for (int k = 0; k < 2; ++k) {
    u[4 * k + 0] = _mm512_shuffle_f64x2(t[4 * k + 0], t[4 * k + 2], 0x88);
    u[4 * k + 1] = _mm512_shuffle_f64x2(t[4 * k + 1], t[4 * k + 3], 0x88);
    u[4 * k + 2] = _mm512_shuffle_f64x2(t[4 * k + 0], t[4 * k + 2], 0xDD);
    u[4 * k + 3] = _mm512_shuffle_f64x2(t[4 * k + 1], t[4 * k + 3], 0xDD);
  }
  for (int k = 0; k < 4; ++k) {
    row[k] = _mm512_shuffle_f64x2(u[k], u[k + 4], 0x88);
    row[k + 4] = _mm512_shuffle_f64x2(u[k], u[k + 4], 0xDD);
  }
}

// Contacts base .. base + m - 1 (m <= 8) of six columns as rows: row[k] = (col[0..5][base + k], 0, 0).
__attribute__((target("avx512f"))) inline void contact_rows(const double* const* col, std::size_t base, std::size_t m,
                                                            __m512d row[8]) {
  const __mmask8 live = static_cast<__mmask8>((1u << m) - 1u);
  __m512d c[8];
  for (int k = 0; k < 6; ++k) c[k] = _mm512_maskz_loadu_pd(live, col[k] + base);
  c[6] = c[7] = _mm512_setzero_pd();
  transpose8(c, row);
}

__attribute__((target("avx512f"))) inline void add_row(double* block, __m512d row) {
  _mm512_storeu_pd(block, _mm512_add_pd(_mm512_loadu_pd(block), row));
}

// Pairs per chunk of passes 2 and 3 in rows (grain_pair_forces): the chunk's geometry and forces,
// 16 columns of it, 16 KiB, stay in L1 between the passes.
constexpr std::size_t kRowsChunk = 128;

__attribute__((target("avx512f"))) void scatter_rows_avx512(std::size_t nt, const int* __restrict ti, const int* __restrict tj,
                                                            const double* const* __restrict col, double* __restrict acc,
                                                            double& D_out, double& amax_out, std::size_t& touching_out,
                                                            bool energy) {
  double D = D_out;
  std::size_t touching = touching_out;
  const double* A = col[6];
  const double* P = col[7];
  const __m512i flip = _mm512_castpd_si512(_mm512_set_pd(0.0, 0.0, 0.0, 0.0, 0.0, -0.0, -0.0, -0.0));  // lanes 0-2: the force on j
  __m512d amax8 = _mm512_set1_pd(amax_out);
  int cur = -1;
  __m512d sum_i = _mm512_setzero_pd();
  for (std::size_t base = 0; base < nt; base += 8) {
    const std::size_t m = std::min<std::size_t>(8, nt - base);
    __m512d row[8];
    contact_rows(col, base, m, row);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t q = base + k;
      const int i = ti[q];
      if (i != cur) {
        if (cur >= 0) _mm512_storeu_pd(acc + kBlock * cur, sum_i);
        cur = i;
        sum_i = _mm512_loadu_pd(acc + kBlock * i);
      }
      sum_i = _mm512_add_pd(sum_i, row[k]);
      add_row(acc + kBlock * tj[q], _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(row[k]), flip)));
      if (energy) D += P[q];
    }
    const __mmask8 live = static_cast<__mmask8>((1u << m) - 1u);
    const __m512d a = _mm512_maskz_loadu_pd(live, A + base);
    // vmaxpd returns its second operand when the first is NaN: a NaN overlap leaves the maximum,
    // as std::max(amax, a) does; lanes past the last contact are left alone.
    amax8 = _mm512_mask_max_pd(amax8, live, a, amax8);
    touching += static_cast<std::size_t>(__builtin_popcount(_mm512_mask_cmp_pd_mask(live, a, _mm512_setzero_pd(), _CMP_GT_OQ)));
  }
  if (cur >= 0) _mm512_storeu_pd(acc + kBlock * cur, sum_i);
  D_out = D;
  amax_out = _mm512_reduce_max_pd(amax8);
  touching_out = touching;
}

// Pass 2's inputs in rows, where the CPU has AVX-512F and the contacts outnumber the grains: the
// gathers of the law (eighteen per pair, each a scalar load and an insert) become two row loads.
// pack_grain_rows_avx512 writes, per grain, the row (x, v, w_x, w_y) of the state the law reads;
// pair_geometry_rows_avx512 takes, per contact, row_i - row_j (row_i + row_j in the two spin lanes),
// and transposes eight contacts into the columns d, u, s_x, s_y of pair_contact_law_columns. The
// numbers are the law's own differences and sums, computed once (the same bits).
__attribute__((target("avx512f"))) void pack_grain_rows_avx512(long n, const double* const* __restrict col, double* __restrict rows) {
  long k = 0;
  for (; k + 8 <= n; k += 8) {
    __m512d c[8], r[8];
    for (int f = 0; f < 8; ++f) c[f] = _mm512_loadu_pd(col[f] + k);
    transpose8(c, r);
    for (int g = 0; g < 8; ++g) _mm512_store_pd(rows + kBlock * (k + g), r[g]);
  }
  for (; k < n; ++k)
    for (int f = 0; f < 8; ++f) rows[kBlock * k + f] = col[f][k];
}

__attribute__((target("avx512f"))) void pair_geometry_rows_avx512(std::size_t n, const int* __restrict pi, const int* __restrict pj,
                                                                  const double* __restrict rows, double* const* __restrict out) {
  constexpr __mmask8 kSpin = 0xC0;  // lanes 6, 7: w_i + w_j
  for (std::size_t base = 0; base < n; base += 8) {
    const std::size_t m = std::min<std::size_t>(8, n - base);
    __m512d d[8], c[8];
    for (std::size_t k = 0; k < 8; ++k) {
      if (k < m) {
        const __m512d a = _mm512_load_pd(rows + kBlock * pi[base + k]);
        const __m512d b = _mm512_load_pd(rows + kBlock * pj[base + k]);
        d[k] = _mm512_mask_add_pd(_mm512_sub_pd(a, b), kSpin, a, b);
      } else {
        d[k] = _mm512_setzero_pd();
      }
    }
    transpose8(d, c);
    const __mmask8 live = static_cast<__mmask8>((1u << m) - 1u);
    for (int f = 0; f < 8; ++f) _mm512_mask_storeu_pd(out[f] + base, live, c[f]);
  }
}

// move_grain_blocks eight grains at a time: their blocks transposed into the six columns, and
// cleared (the same values moved; nothing is computed).
__attribute__((target("avx512f"))) void move_grain_blocks_avx512(long n, double* __restrict acc, double* const* __restrict out) {
  long k = 0;
  for (; k + 8 <= n; k += 8) {
    __m512d b[8], c[8];
    for (int g = 0; g < 8; ++g) b[g] = _mm512_loadu_pd(acc + kBlock * (k + g));
    transpose8(b, c);
    for (int col = 0; col < 6; ++col) _mm512_storeu_pd(out[col] + k, c[col]);
    for (int g = 0; g < 8; ++g) _mm512_storeu_pd(acc + kBlock * (k + g), _mm512_setzero_pd());
  }
  for (; k < n; ++k) {
    double* a = acc + kBlock * k;
    for (int col = 0; col < 6; ++col) out[col][k] = a[col];
    for (int c = 0; c < kBlock; ++c) a[c] = 0.0;
  }
}

GDS_AVX512_DIAGNOSTICS_POP
#endif

// The grains' blocks of pass 3 into the force and torque arrays, clearing the blocks for the next
// evaluation on the way (one pass instead of a copy and a clear).
GDS_SIMD_CLONES
void move_grain_blocks(long n, double* __restrict acc, double* __restrict f0, double* __restrict f1, double* __restrict f2,
                       double* __restrict t0, double* __restrict t1, double* __restrict t2) {
  for (long k = 0; k < n; ++k) {
    double* a = acc + kBlock * k;
    f0[k] = a[0]; f1[k] = a[1]; f2[k] = a[2];
    t0[k] = a[3]; t1[k] = a[4]; t2[k] = a[5];
    for (int c = 0; c < kBlock; ++c) a[c] = 0.0;
  }
}

}  // namespace

// Pass 1 of grain_pair_forces: the near pairs that touch (engine/lists/pair_filter.hpp), into
// touch_i_, touch_j_ (pi, pj point there after); returns their count. Since the refine no pair's
// distance has changed by more than 2 near_moved_.pair (eq. 8): a pair that touches now was closer
// than 2r + 2 near_moved_.pair at the refine. Those first, from the squares the refine kept
// (contiguous, no positions read), then the distance test on them alone. (The margin, 1e-6 r,
// covers the round-off of the squares.)
std::size_t System::touching_pairs(const int*& pi, const int*& pj) {
  const double r = mat_.radius_m;
  const std::size_t np = near_.pair_i.size();
  std::size_t nc = np;
  if (near_.pair_d2.size() == np) {
    const double reach = 2.0 * r + 2.0 * near_moved_.pair + 1e-6 * r;
    nc = pairs_below(np, pi, pj, near_.pair_d2.data(), reach * reach, maybe_i_.data(), maybe_j_.data());
    pi = maybe_i_.data();
    pj = maybe_j_.data();
  }
  pack_positions();
  const std::size_t n = pairs_closer_than(nc, pi, pj, position_rows_.data(), 4.0 * r * r, touch_i_.data(), touch_j_.data());
  pi = touch_i_.data();
  pj = touch_j_.data();
  return n;
}

// Grain-grain contacts over the near list, in the passes above: find the touching pairs, gather
// their velocities, evaluate the law, add the forces to the grains. The grains' sums start here,
// from zero: in f and tau, or in the blocks of pass 3 (sums_in_blocks_), which the cavity's
// contacts then add to and finish_grain_sums moves into f and tau. (Evaluating the law and adding
// its force inside one loop made each contact wait for the one before through the shared grain's
// force: about 30 ns per contact in a resting packing; the passes take about a third of that.)
template <bool kEnergy>
void System::grain_pair_forces(const SoA3& v, const SoA3& w) {
  const double r = mat_.radius_m;
  const std::size_t np = near_.pair_i.size();
  if (contact_[0].size() < np) {
    for (auto* a : {&maybe_i_, &maybe_j_, &touch_i_, &touch_j_}) a->resize(np + kPairFilterSlack);
    for (auto& c : contact_) c.resize(np);
  }
  // In a resting packing nearly every near pair touches, and the law on all of them costs less
  // than finding the touching ones first; in a fluidised bed most do not, and compacting pays.
  // Either way the sums are the same bit for bit (pass 2), so the choice follows the last step.
  const int* pi = near_.pair_i.data();
  const int* pj = near_.pair_j.data();
  std::size_t n = np;
  const bool compact = pair_pass_ == PairPass::touching_only || (pair_pass_ == PairPass::adaptive && 4 * last_touching_ < 3 * np);
  if (compact) n = touching_pairs(pi, pj);
  auto& C = contact_;  // F (0-2), T (3-5), A (6), P (7)
  const long ng = g_.size();
  const bool in_blocks = grain_sums_ == GrainSums::blocks || grain_sums_ == GrainSums::block_rows ||
                         (grain_sums_ == GrainSums::adaptive && n > static_cast<std::size_t>(ng));
  const bool in_rows = in_blocks && sums_in_rows();
  double D = 0, amax = acc_overlap_;
  std::size_t touching = 0;
#if GDS_HAVE_AVX512
  if (in_rows) {
    const double* state[8] = {g_.x.col(0).data(), g_.x.col(1).data(), g_.x.col(2).data(), v.col(0).data(),
                              v.col(1).data(),    v.col(2).data(),    w.col(0).data(),    w.col(1).data()};
    pack_grain_rows_avx512(ng, state, pair_rows_.data());
    // Passes 2 and 3 chunk by chunk, so that the chunk's geometry and forces stay in L1 between
    // the passes; the same operations in the same order (the scatter's sums and D run on from one
    // chunk to the next), so the same bits.
    auto& G = geometry_;
    if (G[0].size() < kRowsChunk)
      for (auto& c : G) c.resize(kRowsChunk);
    double* geo[8] = {G[0].data(), G[1].data(), G[2].data(), G[3].data(), G[4].data(), G[5].data(), G[6].data(), G[7].data()};
    const double* cols[8] = {C[0].data(), C[1].data(), C[2].data(), C[3].data(), C[4].data(), C[5].data(), C[6].data(), C[7].data()};
    for (std::size_t base = 0; base < n; base += kRowsChunk) {
      const std::size_t m = std::min(kRowsChunk, n - base);
      pair_geometry_rows_avx512(m, pi + base, pj + base, pair_rows_.data(), geo);
      pair_contact_law_columns(m, r, mat_.contact.k_grain, mat_.contact.law, pi + base, pj + base, G[0].data(), G[1].data(), G[2].data(), G[3].data(),
                               G[4].data(), G[5].data(), G[6].data(), G[7].data(), w.col(2).data(), C[0].data(), C[1].data(),
                               C[2].data(), C[3].data(), C[4].data(), C[5].data(), C[6].data(), C[7].data());
      scatter_rows_avx512(m, pi + base, pj + base, cols, pair_acc_.data(), D, amax, touching, kEnergy);
    }
    sums_in_blocks_ = true;
  } else
#endif
  {
    pair_contact_law(n, r, mat_.contact.k_grain, mat_.contact.law, pi, pj, g_.x.col(0).data(), g_.x.col(1).data(), g_.x.col(2).data(),
                     v.col(0).data(), v.col(1).data(), v.col(2).data(), w.col(0).data(), w.col(1).data(), w.col(2).data(),
                     C[0].data(), C[1].data(), C[2].data(), C[3].data(), C[4].data(), C[5].data(), C[6].data(), C[7].data());
    if (in_blocks) {
      scatter_to_blocks<kEnergy>(n, pi, pj, C[0].data(), C[1].data(), C[2].data(), C[3].data(), C[4].data(), C[5].data(),
                                 C[6].data(), C[7].data(), pair_acc_.data(), D, amax, touching);
      sums_in_blocks_ = true;  // copied into f and tau by finish_grain_sums, after the cavity's contacts
    } else {
      sums_in_blocks_ = false;
      if (!forces_cleared_) {
        g_.f.setZero();
        g_.tau.setZero();
      }
      scatter_to_arrays<kEnergy>(n, pi, pj, C[0].data(), C[1].data(), C[2].data(), C[3].data(), C[4].data(), C[5].data(),
                                 C[6].data(), C[7].data(), g_.f.col(0).data(), g_.f.col(1).data(), g_.f.col(2).data(),
                                 g_.tau.col(0).data(), g_.tau.col(1).data(), g_.tau.col(2).data(), D, amax, touching);
    }
  }
  forces_cleared_ = false;
  last_touching_ = touching;
  pair_candidates_ += static_cast<long long>(np);
  pair_contacts_ += static_cast<long long>(touching);
  acc_D_ += D;
  acc_overlap_ = amax;
}

// The contacts of the grains with the cavity's surfaces, in three passes like the pairs: collect
// the touching (grain, surface) contacts with their overlap, normal and stiffness (each surface
// kind's collect, engine/surfaces/surfaces.hpp, in the order of Surfaces), evaluate the law on all of them
// in one loop, add the forces to the grains. A surface moves with the cavity at (0, 0, zdot) and
// does not rotate; the reaction goes into F_part. Features a scene lacks have empty lists and
// cost nothing.
void System::collect_cavity_contacts() const {
  std::size_t cap = 0;
  Surfaces::for_each([&](auto kind) { cap += decltype(kind)::candidates(list_of<decltype(kind)>(near_.surfaces)); });
  CavityContacts& c = cavity_;
  if (c.grain.size() < cap) {
    c.grain.resize(cap);
    for (auto& col : c.col) col.resize(cap);
  }
  using C = CavityContacts;
  ContactSink sink{c.grain.data(), c.col[C::kA].data(), c.col[C::kNx].data(), c.col[C::kNy].data(), c.col[C::kNz].data(), c.col[C::kK].data(), 0};
  const GrainPositions p{g_.x.col(0).data(), g_.x.col(1).data(), g_.x.col(2).data(), g_.size(), cav_.z};
  std::size_t* end = c.segment_end.data();
  Surfaces::for_each([&](auto kind) {
    using Kind = decltype(kind);
    Kind::collect(geo_, p, mat_.radius_m, mat_.contact, list_of<Kind>(near_.surfaces), sink, end, surface_scratch_);
    end += Kind::kSegments;
  });
}

namespace {

// The law on n cavity contacts (§3): grain of radius r at velocity V, spin W, against a surface
// moving at (0, 0, zdot). In: normal N, overlap A, stiffness K. Out: F (on the grain), T
// (torque), P (dissipated power). Independent iterations, like pair_contact_law.
GDS_SIMD_CLONES
void cavity_contact_law(std::size_t n, double r, double zdot, const ContactLaw law, const double* __restrict Nx,
                        const double* __restrict Ny, const double* __restrict Nz, const double* __restrict A,
                        const double* __restrict K, const double* __restrict Vx, const double* __restrict Vy,
                        const double* __restrict Vz, const double* __restrict Wx, const double* __restrict Wy,
                        const double* __restrict Wz, double* __restrict Fx, double* __restrict Fy, double* __restrict Fz,
                        double* __restrict Tx, double* __restrict Ty, double* __restrict Tz, double* __restrict P) {
  for (std::size_t q = 0; q < n; ++q) {
    const double nx = Nx[q], ny = Ny[q], nz = Nz[q];
    // v = v_i - r w_i x n - (0, 0, zdot)
    const double vx = Vx[q] - r * (Wy[q] * nz - Wz[q] * ny);
    const double vy = Vy[q] - r * (Wz[q] * nx - Wx[q] * nz);
    const double vz = (Vz[q] - r * (Wx[q] * ny - Wy[q] * nx)) - zdot;
    const ScalarForce f = contact_law_scalar(law, K[q], A[q], nx, ny, nz, vx, vy, vz);
    Fx[q] = f.fx;
    Fy[q] = f.fy;
    Fz[q] = f.fz;
    const double mx = -r * nx, my = -r * ny, mz = -r * nz;  // torque (-r n) x F_t
    Tx[q] = my * f.tz - mz * f.ty;
    Ty[q] = mz * f.tx - mx * f.tz;
    Tz[q] = mx * f.ty - my * f.tx;
    P[q] = f.dissipation_W;
  }
}

// The velocities and spins of the contacts' grains, in contact order (restrict-qualified
// columns: through the Eigen arrays GCC reloaded every column's pointer for every contact).
void gather_contact_state(std::size_t n, const int* __restrict idx, const double* __restrict v0, const double* __restrict v1,
                          const double* __restrict v2, const double* __restrict w0, const double* __restrict w1,
                          const double* __restrict w2, double* __restrict Vx, double* __restrict Vy, double* __restrict Vz,
                          double* __restrict Wx, double* __restrict Wy, double* __restrict Wz) {
  for (std::size_t q = 0; q < n; ++q) {
    const int i = idx[q];
    Vx[q] = v0[i]; Vy[q] = v1[i]; Vz[q] = v2[i];
    Wx[q] = w0[i]; Wy[q] = w1[i]; Wz[q] = w2[i];
  }
}

// The grains' sums where the cavity's contacts add to them: f and tau, or the blocks of pass 3.
struct GrainArrays {
  double* col[6];  // f (3), tau (3)
  double& at(int i, int k) const { return col[k][i]; }
};
struct GrainBlocks {
  double* acc;
  double& at(int i, int k) const { return acc[kBlock * i + k]; }
};

// Adds the cavity contacts' forces and torques to the grains in contact order; F_part and D summed
// per surface (per obstacle set), then added.
template <bool kEnergy, class Sums>
void add_cavity_contacts(const std::size_t* segment_end, std::size_t segments, const int* __restrict idx,
                         const double* __restrict Fx, const double* __restrict Fy, const double* __restrict Fz,
                         const double* __restrict Tx, const double* __restrict Ty, const double* __restrict Tz,
                         const double* __restrict A, const double* __restrict P, const Sums sums, double& F_part,
                         double& D_total, double& amax) {
  double a_max = amax;
  std::size_t q = 0;
  for (std::size_t seg = 0; seg < segments; ++seg) {
    const std::size_t end = segment_end[seg];
    double Fp = 0, D = 0;
    for (; q < end; ++q) {
      const int i = idx[q];
      const double F[6] = {Fx[q], Fy[q], Fz[q], Tx[q], Ty[q], Tz[q]};
      for (int k = 0; k < 6; ++k) sums.at(i, k) += F[k];
      Fp -= F[2];
      a_max = std::max(a_max, A[q]);
      if constexpr (kEnergy) D += P[q];
    }
    F_part += Fp;
    D_total += D;
  }
  amax = a_max;
}

}  // namespace

template <bool kEnergy>
void System::boundary_forces(const SoA3& v, const SoA3& w, double zdot) {
  collect_cavity_contacts();
  CavityContacts& c = cavity_;
  using C = CavityContacts;
  const std::size_t n = c.segment_end.back();
  const int* idx = c.grain.data();
  double* Vx = c.col[C::kVx].data(); double* Vy = c.col[C::kVy].data(); double* Vz = c.col[C::kVz].data();
  double* Wx = c.col[C::kWx].data(); double* Wy = c.col[C::kWy].data(); double* Wz = c.col[C::kWz].data();
  gather_contact_state(n, idx, v.col(0).data(), v.col(1).data(), v.col(2).data(), w.col(0).data(), w.col(1).data(), w.col(2).data(),
                       Vx, Vy, Vz, Wx, Wy, Wz);
  cavity_contact_law(n, mat_.radius_m, zdot, mat_.contact.law, c.col[C::kNx].data(), c.col[C::kNy].data(), c.col[C::kNz].data(), c.col[C::kA].data(),
                     c.col[C::kK].data(), Vx, Vy, Vz, Wx, Wy, Wz, c.col[C::kFx].data(), c.col[C::kFy].data(),
                     c.col[C::kFz].data(), c.col[C::kTx].data(), c.col[C::kTy].data(), c.col[C::kTz].data(),
                     c.col[C::kP].data());
  // the same contacts in the same order, into wherever the pair forces left the grains' sums
  const auto add = [&](auto sums) {
    add_cavity_contacts<kEnergy>(c.segment_end.data(), c.segment_end.size(), c.grain.data(), c.col[C::kFx].data(),
                                 c.col[C::kFy].data(), c.col[C::kFz].data(), c.col[C::kTx].data(), c.col[C::kTy].data(),
                                 c.col[C::kTz].data(), c.col[C::kA].data(), c.col[C::kP].data(), sums, acc_Fpart_, acc_D_,
                                 acc_overlap_);
  };
  if (sums_in_blocks_) add(GrainBlocks{pair_acc_.data()});
  else add(GrainArrays{{g_.f.col(0).data(), g_.f.col(1).data(), g_.f.col(2).data(), g_.tau.col(0).data(), g_.tau.col(1).data(),
                        g_.tau.col(2).data()}});
}

void System::finish_grain_sums() {
  if (!sums_in_blocks_) return;
#if GDS_HAVE_AVX512
  if (sums_in_rows()) {
    double* out[6] = {g_.f.col(0).data(), g_.f.col(1).data(), g_.f.col(2).data(), g_.tau.col(0).data(), g_.tau.col(1).data(),
                      g_.tau.col(2).data()};
    move_grain_blocks_avx512(g_.size(), pair_acc_.data(), out);
    sums_in_blocks_ = false;
    return;
  }
#endif
  move_grain_blocks(g_.size(), pair_acc_.data(), g_.f.col(0).data(), g_.f.col(1).data(), g_.f.col(2).data(), g_.tau.col(0).data(),
                    g_.tau.col(1).data(), g_.tau.col(2).data());
  sums_in_blocks_ = false;
}

double System::kinetic_energy_grains() const {
  finish_kick();
  return 0.5 * mat_.mass_kg * g_.v.square().sum() + 0.5 * mat_.inertia_kg_m2 * g_.w.square().sum();
}

double System::elastic_energy() const {
  const double r = mat_.radius_m;
  double U = 0;
  for (std::size_t q = 0; q < near_.pair_i.size(); ++q) {
    const double a = 2.0 * r - (row3(g_.x, near_.pair_i[q]) - row3(g_.x, near_.pair_j[q])).norm();
    if (a > 0) U += contact_elastic_energy(mat_.contact.k_grain, a);
  }
  // The surfaces' contacts as the force loop collects them (same overlaps, same order).
  collect_cavity_contacts();
  const auto& c = cavity_;
  for (std::size_t q = 0; q < c.segment_end.back(); ++q)
    U += contact_elastic_energy(c.col[CavityContacts::kK][q], c.col[CavityContacts::kA][q]);
  return U;
}

double System::device_energy() const {
  const double M = scene_.primary.mass_kg, g = scene_.gravity_m_per_s2;
  return 0.5 * M * cav_.zdot * cav_.zdot + M * g * cav_.z + kinetic_energy_grains() +
         mat_.mass_kg * g * g_.x.col(2).sum() + elastic_energy();
}

void System::reset_energy_account() {
  energy_.work_F = 0;
  energy_.dissipated = 0;
  energy_.E0 = device_energy();
  energy_.power_F = last_.F * cav_.zdot;
  energy_.power_D = last_.dissipation_W;
}

}  // namespace gds
