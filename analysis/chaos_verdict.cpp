#include "analysis/chaos_verdict.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <vector>

#include "engine/common/number_text.hpp"

namespace gds::analysis {

const char* to_string(Regime r) {
  switch (r) {
    case Regime::periodic: return "periodic";
    case Regime::quasi_periodic: return "quasi_periodic";
    case Regime::chaotic: return "chaotic";
    case Regime::undetermined: return "undetermined";
  }
  return "?";
}

const char* to_string(VerdictReason r) {
  switch (r) {
    case VerdictReason::none: return "none";
    case VerdictReason::too_few_periods: return "too_few_periods";
    case VerdictReason::noise_dominated: return "noise_dominated";
    case VerdictReason::inconsistent: return "inconsistent";
    case VerdictReason::needs_twins: return "needs_twins";
    case VerdictReason::twins_inconclusive: return "twins_inconclusive";
  }
  return "?";
}

namespace {

std::string ci(const DispersionEstimate& e) {
  char b[96];
  std::snprintf(b, sizeof b, "D%zu=%.3g [%.3g, %.3g]", e.k, e.value, e.lo, e.hi);
  return b;
}

void summarise(ChaosVerdict& v) {
  const auto& e = v.evidence;
  std::string s = to_string(v.regime);
  if (v.regime == Regime::periodic) s += " k=" + std::to_string(v.period);
  if (v.regime == Regime::chaotic && e.bands > 1) s += " (" + std::to_string(e.bands) + " bands)";
  s += " (" + std::string(to_string(v.reason)) + "): " + std::to_string(v.periods) + " periods";
  if (e.D1.replicates) s += ", " + ci(e.D1);
  if (e.Dk.replicates && e.Dk.k != 1) s += ", " + ci(e.Dk);
  if (std::isfinite(e.floor)) s += ", floor " + printf_text("%.3g", e.floor) + " (" + e.floor_source + ")";
  if (e.twins) {
    s += ", twins " + std::string(to_string(e.twins->behaviour));
    if (std::isfinite(e.twins->multiplier)) s += " mu=" + printf_text("%.3g", e.twins->multiplier);
    if (std::isfinite(e.twins->fsle_lambda)) s += " fsle=" + printf_text("%.3g", e.twins->fsle_lambda) + "/period";
    if (std::isfinite(e.twins->saturation)) s += " sat=" + printf_text("%.2f", e.twins->saturation);
  }
  s += "; info: K=" + printf_text("%.3f", v.zero_one ? v.zero_one->K : -1.0) +
       ", E=" + printf_text("%.3f", v.determinism ? v.determinism->error : -1.0) + "/" +
       printf_text("%.3f", v.determinism ? v.determinism->surrogate_error : -1.0) +
       ", lambda_R=" + printf_text("%.3f", v.lyapunov ? v.lyapunov->exponent : 0.0) + "/period";
  v.summary = s;
}

// The smallest k whose section clusters: D_k < cluster_tol and, for k > 1, clearly tighter than
// at every divisor (D_k < divisor_ratio D_d; one cluster has D_k ~ D_1 for every k). 0: none.
std::size_t cluster_k(const PoincareResult& p, const PoincareOptions& o) {
  for (std::size_t k = 1; k < p.dispersion.size(); ++k) {
    if (!(p.dispersion[k] < o.cluster_tol)) continue;
    bool tighter = true;
    for (std::size_t d = 1; d < k; ++d)
      if (k % d == 0 && !(p.dispersion[k] < o.divisor_ratio * p.dispersion[d])) tighter = false;
    if (tighter) return k;
  }
  return 0;
}

// The information-only indicators (0-1 test, Rosenstein, determinism vs shuffles): computed when
// the series is long enough for them (40 points: N/10 >= 4 lags of the 0-1 test, 20 steps of the
// Rosenstein curve).
void information_indicators(const Section& s, const VerdictOptions& opt, ChaosVerdict& v) {
  if (v.periods < 40) return;
  const std::vector<Point2> p = section_points(s);
  v.zero_one = zero_one_test(s.x, opt.zero_one);
  RosensteinOptions ro = opt.rosenstein;
  ro.dt = 1.0;  // exponent per drive period
  ro.max_steps = std::min<std::size_t>(ro.max_steps, 20);
  ro.theiler = ro.theiler ? ro.theiler : 1;
  if (!s.v.empty()) {
    v.determinism = determinism(p, opt.surrogates, opt.seed, opt.determinism_ratio);
    std::vector<double> st(2 * p.size());
    for (std::size_t i = 0; i < p.size(); ++i) st[2 * i] = p[i].a, st[2 * i + 1] = p[i].b;
    v.lyapunov = rosenstein_states(st, 2, ro);
  } else {
    v.determinism = determinism_scalar(s.x, opt.surrogates, opt.seed, opt.determinism_ratio);
    ro.dimension = 2;  // a map series: delay pairs are the natural state
    ro.delay = 1;
    v.lyapunov = rosenstein(s.x, ro);
  }
}

bool grows(TwinBehaviour b) {
  return b == TwinBehaviour::exponential_growth || b == TwinBehaviour::diffusive_growth || b == TwinBehaviour::fast_growth;
}

struct RungChoice {
  std::size_t rung = 0;
  std::string note;            // how the rungs were weighed (empty: one rung, nothing to weigh)
  std::string cluster_spread;  // non-empty: rule S holds for the deciding rung (the reason's start)
  std::size_t clusters = 0;    // rule S: the k of the clusters
};

// Which rung of a ladder of kicks decides, after Cencini et al. (PRE 62, 427): macroscopic chaos
// is growth at scales above the microscopic floor, so
//   - the floor F is the lowest decay plateau / 2 of any rung (a kick above the floor that dies
//     out onto it);
//   - a rung that grows to the section's spread is chaos only if its plateau lies beyond the
//     floor's own plateau (> floor_factor x 2F): a kick below the floor carried up to it is the
//     many-body jitter, not an instability of the damper's motion;
//   - rule S (clustered sections, k >= 2): a flat plateau at about the spread of the k clusters
//     (0.5..max_saturation x 2 D_k) that stays far below the band (< min_saturation x 2 D_1), so the
//     twins keep to their cluster, is a stable k-cycle with jitter, its floor D_k - unless the
//     growth to it is a resolved exponential (banded chaos);
//   - else the decaying rung with the largest kick (a stable cycle), else rule S, else the largest
//     usable kick.
// Slipped rungs (saturation > max_saturation: another phase or attractor) are not used.
RungChoice weigh_rungs(const VerdictEvidence& e, const VerdictOptions& opt) {
  RungChoice c;
  const auto& R = e.rungs;
  auto usable = [&](const TwinResult& r) {
    return r.behaviour != TwinBehaviour::none && !(std::isfinite(r.saturation) && r.saturation > opt.max_saturation);
  };
  // F: half the plateau a decaying rung came down to, flat or still decaying (a smaller kick that
  // grows no higher than where a larger one decays to has not left the floor's scale either; the
  // plateau, an RMS over the last third, rather than the noisy last point of a decay still going on)
  double F = NAN;
  for (const auto& r : R)
    if (usable(r) && r.behaviour == TwinBehaviour::decay && r.plateau > 0) F = std::isfinite(F) ? std::min(F, r.plateau / 2.0) : r.plateau / 2.0;
  // the clusters' k: the clustered k, else the section's own period (a k-cycle whose D_k is not
  // tighter than at every divisor still has k clusters)
  const std::size_t k = e.cluster_k ? e.cluster_k : e.Dk.k;
  auto cluster_shape = [&](const TwinResult& r) {
    if (k < 2 || !r.plateau_flat || !(e.Dk.value > 0) || !(e.D1.value > 0)) return false;
    if (e.Dk.k != k) return false;  // (D_k is the dispersion at the clusters' k)
    const double s_k = r.plateau / (2.0 * e.Dk.value), s_1 = r.plateau / (2.0 * e.D1.value);
    return s_k >= opt.min_saturation && s_k <= opt.max_saturation && s_1 < opt.min_saturation && r.behaviour != TwinBehaviour::exponential_growth;
  };
  auto eps = [&](std::size_t i) { return printf_text("%.3g", i < e.rung_epsilon.size() ? e.rung_epsilon[i] : NAN); };
  std::string below_floor;  // rungs whose growth only reached the floor
  std::optional<std::size_t> chaos, decay, cluster, first;
  for (std::size_t i = 0; i < R.size(); ++i) {
    const TwinResult& r = R[i];
    if (!usable(r)) continue;
    if (!first) first = i;
    if (grows(r.behaviour) && std::isfinite(r.saturation) && r.saturation >= opt.min_saturation && !cluster_shape(r)) {
      if (std::isfinite(F) && !(r.plateau > opt.floor_factor * 2.0 * F)) {
        below_floor += (below_floor.empty() ? "" : ", ") + eps(i);
      } else if (!chaos) {
        chaos = i;
      }
    }
    if (r.behaviour == TwinBehaviour::decay && !decay) decay = i;
    if (cluster_shape(r) && !cluster) cluster = i;
  }
  if (chaos) c.rung = *chaos;
  else if (decay) c.rung = *decay;  // (a decay onto the cluster spread says the same, with its multiplier)
  else if (cluster) c.rung = *cluster;
  else if (first) c.rung = *first;
  if (!chaos && !decay && cluster) {
    const TwinResult& r = R[*cluster];
    c.clusters = k;
    c.cluster_spread = "twins settle at the spread of the " + std::to_string(k) + " clusters (plateau " + printf_text("%.3g", r.plateau) + " = " +
                       printf_text("%.2f", r.plateau / (2.0 * e.Dk.value)) + " x 2 D" + std::to_string(k) + ", " +
                       printf_text("%.2f", r.plateau / (2.0 * e.D1.value)) +
                       " x the band 2 D1) and keep to their cluster: a stable " + std::to_string(k) + "-cycle with many-body jitter, its floor D" +
                       std::to_string(k) + " (twins " + to_string(r.behaviour) + ")";
  }
  if (R.size() > 1) {
    c.note = "ladder of " + std::to_string(R.size()) + " kicks (epsilon";
    for (std::size_t i = 0; i < R.size(); ++i)
      c.note += std::string(i ? ", " : " ") + eps(i) + ": " + to_string(R[i].behaviour) + " d0 " + printf_text("%.3g", R[i].d0) + " -> " +
                printf_text("%.3g", R[i].plateau);
    c.note += "), epsilon " + eps(c.rung) + " decides";
    if (std::isfinite(F)) c.note += ", floor " + printf_text("%.3g", F) + " from the decay";
  }
  if (!below_floor.empty())
    c.note += std::string(c.note.empty() ? "" : "; ") + "epsilon " + below_floor + " grew only to the floor's plateau " +
              printf_text("%.3g", 2.0 * F) + " (a kick below the many-body floor carried up to it, not chaos)";
  return c;
}

// The steps of classify, in its order. Each step that can decide sets the verdict's regime,
// period, reason and reason_text; classify summarises whichever decided.

// Too few section points even for an exact period.
void too_few_for_a_period(const VerdictOptions& opt, ChaosVerdict& v) {
  v.reason = VerdictReason::too_few_periods;
  v.reason_text = std::to_string(v.periods) + " section points: at least " + std::to_string(opt.min_periods_periodic) +
                  " are needed for an exact period and " + std::to_string(opt.min_periods) +
                  " for any other verdict; run more periods";
  v.poincare.points = v.periods;
}

// The section's own evidence: the Poincare analysis, D_1, the clustered k, D_k at the section's
// period (else the clustered k, else 1) and the information-only indicators.
void measure_section(const Section& s, const VerdictOptions& opt, ChaosVerdict& v) {
  auto& e = v.evidence;
  v.poincare = analyse_section(s, opt.poincare);
  const std::vector<Point2> pts = section_points(s);
  e.D1 = dispersion_estimate(pts, 1, opt.bootstrap);
  e.cluster_k = cluster_k(v.poincare, opt.poincare);
  const std::size_t kk = v.poincare.kind == SectionKind::periodic ? v.poincare.period : (e.cluster_k ? e.cluster_k : 1);
  e.Dk = kk == 1 ? e.D1 : dispersion_estimate(pts, kk, opt.bootstrap);
  information_indicators(s, opt, v);
}

// 1. exactly periodic: round-off level scatter needs no statistics
bool exactly_periodic(const PoincareOptions& po, ChaosVerdict& v) {
  if (v.poincare.kind != SectionKind::periodic || !(v.poincare.dispersion[v.poincare.period] < po.exact_tol)) return false;
  v.regime = Regime::periodic;
  v.period = v.poincare.period;
  v.reason_text = "D" + std::to_string(v.period) + " below " + printf_text("%.0e", po.exact_tol) + " (exact period)";
  return true;
}

// 2. every other verdict needs a D_k with a meaningful uncertainty
void too_few_for_statistics(const VerdictOptions& opt, ChaosVerdict& v) {
  v.reason = VerdictReason::too_few_periods;
  v.reason_text = std::to_string(v.periods) + " section points: a verdict on a section that is not exactly periodic needs " +
                  std::to_string(opt.min_periods) + " (D_k's block-bootstrap interval); run more periods";
}

// 3. the twins: every rung analysed against the section's scales, the deciding rung chosen
// (weigh_rungs). Returns the choice (rung 0, nothing else, without twins).
RungChoice analyse_rungs(const Section& s, const TwinData* twin_data, const VerdictOptions& opt, VerdictEvidence& e) {
  if (!twin_data || twin_data->empty()) return {};
  for (const TwinData& rung : twin_rungs(*twin_data)) {
    TwinResult r = analyse_twins(rung, s.scale_x, s.scale_v, e.D1.value, opt.twins);
    // the saturation of a banded / clustered section is measured against its own cluster spread
    if (e.cluster_k > 1 && r.plateau > 0) r.saturation = r.plateau / (2.0 * e.Dk.value);
    e.rungs.push_back(std::move(r));
    e.rung_epsilon.push_back(rung.epsilon);
  }
  RungChoice c = weigh_rungs(e, opt);
  e.deciding_rung = c.rung;
  e.rung_note = c.note;
  e.twins = e.rungs[c.rung];
  return c;
}

// The deciding twins when they can judge the main run's branch, else nullptr.
// Twins that end further apart than two independent points of the section at their phase
// (saturation > max_saturation) are no longer on the main run's branch: they slipped to another
// phase of the k-cycle or to a coexisting attractor, and a phase-by-phase difference says
// nothing about the stability of either. The section decides then, and says so (`slip_note`).
const TwinResult* twins_on_branch(const VerdictEvidence& e, const VerdictOptions& opt, std::string& slip_note) {
  const TwinResult* tw = e.twins && e.twins->behaviour != TwinBehaviour::none ? &*e.twins : nullptr;
  if (tw && std::isfinite(tw->saturation) && tw->saturation > opt.max_saturation) {
    slip_note = " (twins end " + printf_text("%.3g", tw->saturation) +
                " x the section's own spread apart: they left the main run's branch - another phase of the cycle or a "
                "coexisting attractor - so they cannot judge its stability; twins with a smaller epsilon would)";
    tw = nullptr;
  }
  return tw;
}

// The jitter floor: measured by the twins (decay plateau), else given by the caller.
void jitter_floor(const TwinResult* tw, const VerdictOptions& opt, VerdictEvidence& e) {
  if (tw && tw->behaviour == TwinBehaviour::decay && std::isfinite(tw->floor)) {
    e.floor = tw->floor;
    e.floor_source = tw->floor_upper_bound ? "twins_upper_bound" : "twins";
  } else if (std::isfinite(opt.jitter_floor)) {
    e.floor = opt.jitter_floor;
    e.floor_source = "caller";
  }
  if (std::isfinite(e.floor)) e.scatter_above_floor = e.Dk.lo > opt.floor_factor * e.floor;
}

// 4a. rule S: the twins settle at the spread of the k clusters and keep to their cluster
void cluster_spread_verdict(const TwinResult& tw, const RungChoice& c, const VerdictOptions& opt, const std::string& dk, ChaosVerdict& v) {
  auto& e = v.evidence;
  v.regime = Regime::periodic;
  v.period = c.clusters;
  e.floor = tw.plateau / 2.0;
  e.floor_source = "twins_cluster_spread";
  e.scatter_above_floor = e.Dk.lo > opt.floor_factor * e.floor;
  v.reason_text = c.cluster_spread + "; " + dk + (e.rung_note.empty() ? "" : "; " + e.rung_note);
}

// 4, the twins decide, by how they behave (k: the cycle's k, 0 if the section clusters at none):
void twins_decay(const TwinResult& tw, std::size_t k, const VerdictOptions& opt, const std::string& dk, ChaosVerdict& v) {
  const auto& e = v.evidence;
  if (k) {
    v.regime = Regime::periodic;
    v.period = k;
    v.reason_text = "twins decay" +
                    (std::isfinite(tw.multiplier) ? " (multiplier " + printf_text("%.3g", tw.multiplier) + "/period)" : std::string()) +
                    ": stable " + std::to_string(k) + "-cycle; " + dk;
    if (e.scatter_above_floor)
      v.reason_text += " is above " + printf_text("%.3g", opt.floor_factor) + " x the twins' floor " + printf_text("%.3g", e.floor) +
                       ": the scatter is not the dynamics' own sensitivity (an outside force, a drift or an unsettled transient)";
    else
      v.reason_text += " is the jitter floor " + printf_text("%.3g", e.floor);
  } else {
    v.reason = VerdictReason::twins_inconclusive;
    v.reason_text = "twins decay (stable to perturbations) but the section clusters at no k <= " +
                    std::to_string(opt.poincare.max_period) + " (D1 " + printf_text("%.3g", e.D1.value) +
                    "): a transient or a long period; run more periods";
  }
}

void twins_exponential_growth(const TwinResult& tw, std::size_t k, const VerdictOptions& opt, ChaosVerdict& v) {
  const double sat = tw.saturation;
  if (std::isfinite(sat) && sat >= opt.min_saturation) {
    v.regime = Regime::chaotic;
    v.evidence.bands = k > 1 ? k : 0;
    v.reason_text = "twins grow exponentially (FSLE " + printf_text("%.3g", tw.fsle_lambda) + "/period over " +
                    std::to_string(tw.fsle.size()) + " scales, slope " + printf_text("%.2f", tw.fsle_slope) + ") to " +
                    printf_text("%.2f", sat) + " of the section's spread by period " + printf_text("%.0f", tw.saturation_period);
    if (std::isfinite(tw.multiplier))
      v.reason_text += "; the kick first decays (multiplier " + printf_text("%.3g", tw.multiplier) +
                       "/period): a stable mean cycle driven irregularly by the many-body dynamics at the scale " +
                       printf_text("%.3g", tw.plateau / 2.0);
  } else {
    v.reason = VerdictReason::twins_inconclusive;
    v.reason_text = "twins grow exponentially but level off at " + printf_text("%.2f", sat) +
                    " of the section's spread: longer twins (more periods L) would show whether they reach it";
  }
}

// Twins carried diffusively up to the section's own spread: the response does not return
// to a cycle; it wanders irregularly at the scale of the attractor, driven by the many-body
// dynamics. For the designer's question (does it settle on a cycle?) that is "chaotic",
// with the mechanism named; only a diffusive spread well below the attractor scale is
// jitter on a cycle.
void twins_diffusive_growth(const TwinResult& tw, std::size_t k, const VerdictOptions& opt, const std::string& dk, ChaosVerdict& v) {
  if (std::isfinite(tw.saturation) && tw.saturation >= opt.min_saturation) {
    v.regime = Regime::chaotic;
    v.evidence.bands = k > 1 ? k : 0;
    v.reason_text = "twins are carried diffusively (FSLE slope " + printf_text("%.2f", tw.fsle_slope) + ") to " +
                    printf_text("%.2f", tw.saturation) + " of the section's spread by period " + printf_text("%.0f", tw.saturation_period) +
                    ": the response does not settle on a cycle but wanders at the scale of the attractor, driven irregularly "
                    "by the many-body dynamics; " + dk;
  } else if (k) {
    v.regime = Regime::periodic;
    v.period = k;
    v.reason_text = "twins separate diffusively (FSLE slope " + printf_text("%.2f", tw.fsle_slope) +
                    "): an irregular force on a stable " + std::to_string(k) + "-cycle; " + dk;
  } else {
    v.reason = VerdictReason::twins_inconclusive;
    v.reason_text = "twins separate diffusively and the section clusters at no k: more periods would tell a slow drift from a long period";
  }
}

// the same question as diffusive growth: twins at the section's own spread within a few
// periods mean the response does not settle, whatever the (unresolved) growth law
void twins_fast_growth(const TwinResult& tw, std::size_t k, const VerdictOptions& opt, const std::string& dk, ChaosVerdict& v) {
  if (std::isfinite(tw.saturation) && tw.saturation >= opt.min_saturation) {
    v.regime = Regime::chaotic;
    v.evidence.bands = k > 1 ? k : 0;
    v.reason_text = "twins reach " + printf_text("%.2f", tw.saturation) + " of the section's spread (plateau " + printf_text("%.3g", tw.plateau) +
                    " from " + printf_text("%.3g", tw.d0) + ") within " + printf_text("%.0f", tw.saturation_period) +
                    " period(s): the response does not settle on a cycle (growth too fast to tell exponential from "
                    "diffusive; twins with a 10x smaller epsilon would resolve it); " + dk;
    return;
  }
  v.reason = VerdictReason::twins_inconclusive;
  v.reason_text = "twins reach their plateau " + printf_text("%.3g", tw.plateau) + " from " + printf_text("%.3g", tw.d0) + " in " +
                  printf_text("%.0f", tw.saturation_period) +
                  " period(s), too fast to tell exponential from diffusive growth: twins with epsilon above the plateau "
                  "(decay -> stable cycle) or 10x smaller (resolved growth) would decide";
}

void twins_neutral(const TwinResult& tw, const VerdictOptions& opt, const std::string& dk, ChaosVerdict& v) {
  if (v.poincare.kind == SectionKind::quasi_periodic) {
    v.regime = Regime::quasi_periodic;
    v.period = v.poincare.period;
    v.reason_text = "twins keep their separation (neutral phase) and the section is an order-preserving closed curve";
  } else if (tw.plateau > tw.d0) {
    v.reason = VerdictReason::twins_inconclusive;
    v.reason_text = "twins level off at " + printf_text("%.3g", tw.plateau) + ", within " + printf_text("%.2g", opt.twins.growth_factor) +
                    " x their start " + printf_text("%.3g", tw.d0) + " (" + dk +
                    "): the scatter is at the scale of the perturbation; twins with epsilon >= 2 x the plateau (decay: "
                    "stable cycle, floor measured) or a jitter floor from seed replicates would decide";
  } else {
    v.reason = VerdictReason::twins_inconclusive;
    v.reason_text = "twins neither grow nor decay beyond their pair-to-pair scatter over " + std::to_string(tw.periods) +
                    " periods: longer twins (more periods L, more pairs) would decide";
  }
}

// 4. twins decide; the cycle's k: the section's period when it has one (a 6-cycle with D1 below
// cluster_tol clusters at k = 1 too, but it is a 6-cycle), else the clustered k
void twins_verdict(const TwinResult& tw, const VerdictOptions& opt, const std::string& dk, ChaosVerdict& v) {
  const std::size_t k = v.poincare.kind == SectionKind::periodic ? v.poincare.period : v.evidence.cluster_k;
  switch (tw.behaviour) {
    case TwinBehaviour::decay: twins_decay(tw, k, opt, dk, v); break;
    case TwinBehaviour::exponential_growth: twins_exponential_growth(tw, k, opt, v); break;
    case TwinBehaviour::diffusive_growth: twins_diffusive_growth(tw, k, opt, dk, v); break;
    case TwinBehaviour::fast_growth: twins_fast_growth(tw, k, opt, dk, v); break;
    case TwinBehaviour::neutral: twins_neutral(tw, opt, dk, v); break;
    case TwinBehaviour::none: break;
  }
  if (!v.evidence.rung_note.empty()) v.reason_text += "; " + v.evidence.rung_note;
}

// 5. the section alone (no usable twins), a periodic section: its scatter against the floor
void periodic_section_verdict(const VerdictOptions& opt, const std::string& dk, const std::string& twins_note, ChaosVerdict& v) {
  auto& e = v.evidence;
  const PoincareOptions& po = opt.poincare;
  const std::size_t k = v.poincare.period;
  if (v.poincare.converging) {
    v.regime = Regime::periodic;
    v.period = k;
    v.reason_text = "the scatter about the " + std::to_string(k) + "-cycle decays (a transient not yet over)";
  } else if (std::isfinite(e.floor)) {
    if (!e.scatter_above_floor) {
      v.regime = Regime::periodic;
      v.period = k;
      v.reason_text = dk + " consistent with the jitter floor " + printf_text("%.3g", e.floor) + " (" + e.floor_source + ")";
    } else {
      v.reason = VerdictReason::needs_twins;
      v.reason_text = dk + " is above " + printf_text("%.3g", opt.floor_factor) + " x the jitter floor " + printf_text("%.3g", e.floor) +
                      ": twins would tell a broad stable cycle (decay) from chaos (exponential growth)" + twins_note;
    }
  } else {
    e.floor = po.noisy_tol;
    e.floor_source = "assumed_noisy_tol";
    if (e.Dk.hi < po.noisy_tol) {
      v.regime = Regime::periodic;
      v.period = k;
      v.reason_text = dk + " below the assumed grain scale " + printf_text("%.3g", po.noisy_tol) +
                      " (no jitter floor measured: twins would measure it)" + twins_note;
    } else {
      v.reason = VerdictReason::needs_twins;
      v.reason_text = dk + " reaches the assumed grain scale " + printf_text("%.3g", po.noisy_tol) +
                      " and a 2-D section cannot tell jitter from high-dimensional chaos: twins (or a jitter floor from seed "
                      "replicates) decide" + twins_note;
    }
  }
}

// 5, a scattered section or a closed curve. The determinism gate is one-sided: a section
// predictable from its own past (E well below the shuffled floor) is low-dimensional, and there K
// and Rosenstein separate a torus from chaos; an unpredictable section proves nothing
// (high-dimensional chaos looks white in 2-D) and stays undetermined until twins are run.
void scattered_section_verdict(const VerdictOptions& opt, const std::string& dk, const std::string& twins_note, ChaosVerdict& v) {
  const auto& e = v.evidence;
  if (!v.determinism->deterministic) {
    v.reason = VerdictReason::noise_dominated;
    v.reason_text = "the section is not predictable from its own past (E " + printf_text("%.3f", v.determinism->error) +
                    " vs shuffled " + printf_text("%.3f", v.determinism->surrogate_error) +
                    "): noise or high-dimensional chaos; twins decide" + twins_note;
    return;
  }
  const double K = v.zero_one->K;
  const bool lyap_pos = v.lyapunov->ok && v.lyapunov->exponent > opt.lyapunov_min;
  const bool lyap_zero = v.lyapunov->ok && !lyap_pos;
  const bool curve = v.poincare.kind == SectionKind::quasi_periodic;
  if ((curve && (K < opt.K_chaotic || lyap_zero)) || (K < opt.K_regular && lyap_zero)) {
    v.regime = Regime::quasi_periodic;
    v.period = curve ? v.poincare.period : 0;
    v.reason_text = "deterministic section, order-preserving curve / K ~ 0 and no growth (section alone)" + twins_note;
  } else if (!curve && e.cluster_k) {
    // Clustered at k with predictable residuals: banded chaos, a thin torus - or red (slowly
    // varying) jitter, which the 2-D predictor also forecasts. Only twins tell them apart.
    v.reason = VerdictReason::needs_twins;
    v.reason_text = dk + ": clustered, with scatter predictable from its own past (E " + printf_text("%.3f", v.determinism->error) +
                    " vs shuffled " + printf_text("%.3f", v.determinism->surrogate_error) +
                    "): banded chaos, a thin torus and slowly varying (red) jitter all look like this; twins decide" + twins_note;
  } else if (!curve && K > opt.K_chaotic && lyap_pos) {
    v.regime = Regime::chaotic;
    v.reason_text = "low-dimensional chaos in the section itself (E " + printf_text("%.3f", v.determinism->error) + " vs " +
                    printf_text("%.3f", v.determinism->surrogate_error) + ", K " + printf_text("%.2f", K) + ", lambda_R " +
                    printf_text("%.2f", v.lyapunov->exponent) + "/period); " + ci(e.D1) + twins_note;
  } else {
    v.reason = VerdictReason::inconsistent;
    v.reason_text = "deterministic section, but the 0-1 test and the Rosenstein slope disagree: twins decide" + twins_note;
  }
}

// The verdict's regime, period and reason, step by step (the steps above); the first step that
// decides ends it.
void decide(const Section& s, const TwinData* twin_data, const VerdictOptions& opt, ChaosVerdict& v) {
  auto& e = v.evidence;
  if (v.periods < opt.min_periods_periodic) {
    too_few_for_a_period(opt, v);
    return;
  }
  measure_section(s, opt, v);
  if (exactly_periodic(opt.poincare, v)) return;
  if (v.periods < opt.min_periods) {
    too_few_for_statistics(opt, v);
    return;
  }
  const RungChoice rungs = analyse_rungs(s, twin_data, opt, e);
  std::string slip_note;
  const TwinResult* tw = twins_on_branch(e, opt, slip_note);
  jitter_floor(tw, opt, e);
  const std::string dk = ci(e.Dk);
  if (tw && !rungs.cluster_spread.empty()) {
    cluster_spread_verdict(*tw, rungs, opt, dk, v);
    return;
  }
  if (tw) {
    twins_verdict(*tw, opt, dk, v);
    return;
  }
  const std::string twins_note =
      !slip_note.empty() ? slip_note : e.twins ? " (twins unusable: " + e.twins->description + ")" : "";
  if (v.poincare.kind == SectionKind::periodic)
    periodic_section_verdict(opt, dk, twins_note, v);
  else
    scattered_section_verdict(opt, dk, twins_note, v);
}

ChaosVerdict classify(const Section& s, const TwinData* twin_data, const VerdictOptions& opt) {
  ChaosVerdict v;
  v.periods = s.size();
  decide(s, twin_data, opt, v);
  summarise(v);
  return v;
}

}  // namespace

ChaosVerdict classify_section(const Section& s, const VerdictOptions& opt) { return classify(s, nullptr, opt); }

ChaosVerdict classify_section(const Section& s, const TwinData& twins, const VerdictOptions& opt) {
  return classify(s, &twins, opt);
}

ChaosVerdict classify_trajectory(std::span<const double> z, std::span<const double> zdot, double dt,
                                 double omega, std::size_t start, const VerdictOptions& opt) {
  const Section s = stroboscopic_section(z, zdot, dt, omega, start);
  ChaosVerdict v = classify_section(s, opt);
  if (z.size() > start + 16) {
    // Transform a whole number of drive periods when T/dt is an integer, so that the drive's
    // harmonics and subharmonics sit exactly on bins (no leakage into "broadband").
    std::size_t len = z.size() - start;
    const double per = 2.0 * std::numbers::pi / omega / dt;
    const double whole = std::floor(static_cast<double>(len) / per);
    const double L = std::round(whole * per);
    if (whole >= 1.0 && std::abs(whole * per - L) < 1e-6 && L >= 16.0) len = static_cast<std::size_t>(L);
    const PowerSpectrum ps = power_spectrum(z.subspan(start, len), dt, Window::hann, true);
    v.spectrum = spectral_split(ps, omega / (2.0 * std::numbers::pi), opt.poincare.max_period);
  }
  return v;
}

}  // namespace gds::analysis
