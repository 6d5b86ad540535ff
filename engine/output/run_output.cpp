#include "engine/output/run_output.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "engine/output/atomic_file.hpp"
#include "engine/scene/scene_io.hpp"
#include "gdsweep/version.hpp"

namespace gds {

std::string utc_now_iso() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

namespace {

// The steps of write_run, one part of the run file each (README.md "HDF5 layout of a run").

// The root's attributes: format, version, status, conventions.
void write_format(const RunResult& run, const h5::Group& root) {
  root.attr("format", std::string("gdsweep-run"));
  root.attr("format_version", static_cast<std::int64_t>(kRunFormatVersion));
  root.attr("status", std::string(status_name(run.status)));
  root.attr("Conventions", std::string(h5::kConventions));  // netCDF-4/CF readers (engine/output/h5.hpp)
}

// /scene: the resolved scene, TOML text, and every scalar as a dataset with its SI unit.
void write_scene(const RunResult& run, const h5::Group& root) {
  const auto scene = root.create_group("scene");
  scene.attr("toml", scene_to_toml(run.scene));
  scene.attr("name", run.scene.name);
  scene.attr("drive.mode", std::string(run.scene.drive.mode == DriveMode::spring_mass ? "spring_mass" : "prescribed"));
  const auto params = scene.create_group("parameters");
  for (const auto& e : scene_entries(run.scene))
    if (e.recorded) params.write_scalar(e.key, e.value, e.unit);
}

// /results: the fundamentals, or a failed run's reason.
void write_results(const RunResult& run, const h5::Group& root) {
  const auto res = root.create_group("results");
  res.attr("status", std::string(status_name(run.status)));
  if (run.status == RunStatus::unstable) {
    // A failed run stores why, where and what would help; it stores no fundamentals.
    res.attr("failure_reason", run.failure.reason);
    res.attr("failure_step", static_cast<std::int64_t>(run.failure.step));
    res.attr("failure_time_s", run.failure.time_s);
    res.attr("hint", run.failure.hint);
  } else {
    const auto& f = run.fundamentals;
    res.write_scalar("A_F", f.A_F, "N");
    res.write_scalar("phi_F", f.phi_F, "rad");
    res.write_scalar("A_G", f.A_G, "m s-2");
    res.write_scalar("phi_G", f.phi_G, "rad");
    res.write_scalar("eta", f.eta, "1");
    res.write_scalar("apparent_mass", f.apparent_mass_kg, "kg");
    res.write_scalar("mass_ratio", f.mass_ratio, "1");
    res.write_scalar("A_G_over_g", f.A_G_over_g, "1");
    res.write_scalar("periods", static_cast<double>(f.periods), "1");
    if (!run.stop_reason.empty()) res.attr("stop_reason", run.stop_reason);  // stop.when = "answer"
    if (run.scene.stop.when == StopWhen::answer && !run.period_sums.empty()) {
      // each measured period's own integrals (engine/run/recorder.hpp), for the intervals of eta, m/m_p
      std::vector<double> ps;
      for (const auto& q : run.period_sums) ps.insert(ps.end(), q.begin(), q.end());
      res.write_matrix("period_integrals", ps.data(), run.period_sums.size(), 4);  // [period][re F, im F (N), re Gamma, im Gamma (m s-2)]
    }
  }
}

// /energy: the energy account (record.energy_balance).
void write_energy(const RunResult& run, const h5::Group& root) {
  const auto en = root.create_group("energy");
  en.write_scalar("work_F", run.energy.work_F_J, "J");
  en.write_scalar("dissipated", run.energy.dissipated_J, "J");
  en.write_scalar("delta_E", run.energy.delta_E_J, "J");
  en.write_scalar("residual", run.energy.residual_J, "J");
  en.write_scalar("relative_residual", run.energy.relative_residual, "1");
}

// /signals: the recorded signals over t.
void write_signals(const RunResult& run, const h5::Group& root) {
  const auto sig = root.create_group("signals");
  const h5::Dataset t = sig.write("t", run.t, "s");
  for (Signal s : run.recorded) sig.write(signal_name(s), run.signals[static_cast<int>(s)], signal_unit(s));
  sig.dimension(t);  // every signal over t
}

// /strobe: the stroboscopic samples.
void write_strobe(const RunResult& run, const h5::Group& root) {
  const auto st = root.create_group("strobe");
  std::vector<double> t, z, zd;
  std::vector<std::int64_t> k, measured;
  for (const auto& s : run.strobe) {
    t.push_back(s.t); z.push_back(s.z); zd.push_back(s.zdot);
    k.push_back(s.period); measured.push_back(s.measured ? 1 : 0);
  }
  const h5::Dataset period = st.write("period", k, "1");
  st.write("t", t, "s");
  st.write("z", z, "m");
  st.write("zdot", zd, "m s-1");
  st.write("measured", measured, "1");
  st.dimension(period);  // every sample over its drive period
}

// /twins: the twin runs (engine/twins/twins.hpp).
void write_twins(const RunResult& run, const h5::Group& root) {
  const auto& tw = run.twins;
  const auto tg = root.create_group("twins");
  tg.attr("pairs", static_cast<std::int64_t>(tw.pairs));
  tg.attr("periods", static_cast<std::int64_t>(tw.periods));
  tg.attr("epsilon", tw.epsilon);
  tg.attr("perturbation", tw.perturbation);
  if (tw.ladder > 1) {  // (a one-rung file keeps the layout it had before the ladder)
    tg.attr("ladder", static_cast<std::int64_t>(tw.ladder));
    tg.attr("ladder_ratio", tw.ladder_ratio);
    tg.write("epsilon_pair", tw.pair_epsilon, "1");
  }
  const auto P = static_cast<std::size_t>(tw.pairs), cols = static_cast<std::size_t>(tw.periods) + 1;
  std::vector<double> dz, dzdot;
  for (std::size_t k = 0; k < P; ++k) {
    dz.insert(dz.end(), tw.dz[k].begin(), tw.dz[k].end());
    dzdot.insert(dzdot.end(), tw.dzdot[k].begin(), tw.dzdot[k].end());
  }
  tg.write("start_period", std::vector<std::int64_t>(tw.start_period.begin(), tw.start_period.end()), "1");
  tg.write("delta_zdot", tw.delta_zdot, "m s-1");
  tg.write_matrix("dz", dz.data(), P, cols, "m");
  tg.write_matrix("dzdot", dzdot.data(), P, cols, "m s-1");
  tg.write_strings("status", tw.status);
  if (tw.settled_stop) {  // (a fixed-length file keeps its layout)
    tg.attr("stop", std::string("settled"));
    tg.attr("min_periods", static_cast<std::int64_t>(tw.min_periods));
    tg.write("periods_pair", std::vector<std::int64_t>(tw.periods_pair.begin(), tw.periods_pair.end()), "period");
  }
  tg.dimension(tg.bare_dimension("pair", P));          // the [P] arrays and the rows of dz, dzdot
  tg.dimension(tg.bare_dimension("period", cols), 1);  // their columns: periods since the start, 0..L
}

// /particles: the grain frames beside the file (engine/output/particle_frames.hpp).
void write_particles(const RunResult& run, const h5::Group& root) {
  const auto pg = root.create_group("particles");
  pg.attr("folder", std::filesystem::path(run.particles_dir).filename().string());  // beside the run file
  pg.attr("frames", static_cast<std::int64_t>(run.particle_frames));
  pg.attr("series", std::string("grains.pvd walls.pvd"));
  pg.attr("frame_of_reference", std::string("lab: z up, the cavity's floor at cavity_z (field data of each frame)"));
}

// /provenance: the build, the clock and the cost of the run.
void write_provenance(const RunResult& run, const h5::Group& root) {
  const auto prov = root.create_group("provenance");
  const auto& p = run.provenance;
  prov.attr("version", std::string(build::kVersion));
  prov.attr("git_commit", std::string(build::kGitCommit));
  prov.attr("compiler", std::string(build::kCompiler));
  prov.attr("build_type", std::string(build::kBuildType));
  prov.attr("created_utc", utc_now_iso());
  prov.attr("dt_s", p.dt_s);
  prov.attr("steps", static_cast<std::int64_t>(p.steps));
  prov.attr("settle_steps", static_cast<std::int64_t>(p.settle_steps));
  prov.attr("wall_time_s", p.wall_time_s);
  prov.attr("settle_wall_time_s", p.settle_wall_time_s);
  prov.attr("ns_per_particle_step", p.ns_per_particle_step);
  prov.attr("cpu_time_s", p.cpu_time_s);
  prov.attr("cpu_ns_per_particle_step", p.cpu_ns_per_particle_step);
  prov.attr("neighbor_rebuilds", static_cast<std::int64_t>(p.rebuilds));
  prov.attr("max_overlap_m", p.max_overlap_m);
  prov.attr("settled_reused", static_cast<std::int64_t>(p.settled_reused ? 1 : 0));
  prov.attr("resumed_from_step", static_cast<std::int64_t>(p.resumed_from_step));
  prov.attr("pair_candidates_per_step", p.pair_candidates_per_step);
  prov.attr("contacts_per_step", p.contacts_per_step);
}

// /settled: the settled packing the run started from.
void write_settled(const RunResult& run, const h5::Group& root) {
  const auto settled = root.create_group("settled");
  settled.attr("key", static_cast<std::int64_t>(run.settled.key));
  settled.attr("settle_time_s", run.settled.settle_time_s);
  settled.attr("settle_steps", static_cast<std::int64_t>(run.settled.settle_steps));
  settled.attr("final_ke_per_grain_J", run.settled.final_ke_per_grain_J);
  const auto rows = static_cast<std::size_t>(run.settled.x_rel.rows());
  settled.write_matrix("x_rel", soa_to_rows(run.settled.x_rel).data(), rows, 3, "m");
  settled.write_matrix("v", soa_to_rows(run.settled.v).data(), rows, 3, "m s-1");
  settled.write_matrix("w", soa_to_rows(run.settled.w).data(), rows, 3, "rad s-1");
  settled.dimension(settled.bare_dimension("grain", rows));  // [grain][xyz]
  settled.dimension(settled.bare_dimension("xyz", 3), 1);
}

}  // namespace

void write_run(const RunResult& run, const h5::Group& root) {
  write_format(run, root);
  write_scene(run, root);
  write_results(run, root);
  if (run.scene.record.energy_balance) write_energy(run, root);
  if (!run.recorded.empty()) write_signals(run, root);
  if (!run.strobe.empty() || run.scene.record.strobe) write_strobe(run, root);
  if (run.twins.pairs > 0) write_twins(run, root);  // twin runs, only when asked for
  if (!run.particles_dir.empty()) write_particles(run, root);
  write_provenance(run, root);
  write_settled(run, root);
}

void write_run_file(const RunResult& run, const std::string& path) {
  replace_file(path, [&](const std::string& tmp) {
    const h5::File f(tmp, h5::File::Mode::in_memory);
    write_run(run, f.root());
    f.save();
  });
}

}  // namespace gds
