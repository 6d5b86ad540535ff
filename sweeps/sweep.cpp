#include "sweeps/sweep.hpp"

#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "analysis/answer.hpp"
#include "engine/output/atomic_file.hpp"
#include "gdsweep/version.hpp"
#include "engine/output/h5.hpp"
#include "engine/common/input_error.hpp"
#include "engine/run/progress.hpp"
#include "engine/scene/scene_io.hpp"
#include "sweeps/continuation.hpp"
#include "sweeps/progress.hpp"
#include "sweeps/scheduler.hpp"

namespace gds::sweep {

namespace fs = std::filesystem;

// ---- signals --------------------------------------------------------------------------------

namespace {
std::atomic<int> g_signal{0};
struct sigaction g_old_int, g_old_term, g_old_hup;

extern "C" void on_signal(int sig) {
  if (g_signal.exchange(sig) != 0) {
    const char msg[] = "\ngdsweep: second signal, exiting now (finished runs are stored; checkpoints stay usable)\n";
    (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
    _exit(128 + sig);
  }
  const char msg[] = "\ngdsweep: stopping: running runs write a checkpoint (signal again to exit at once)\n";
  (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
}
}  // namespace

SignalGuard::SignalGuard() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
  sigaction(SIGHUP, &sa, &g_old_hup);  // a closed terminal or ssh session: a clean stop too
}
SignalGuard::~SignalGuard() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
  sigaction(SIGHUP, &g_old_hup, nullptr);
}
bool stop_signalled() { return g_signal.load() != 0; }
int stop_signal_number() { return g_signal.load(); }
void reset_stop_signal() { g_signal = 0; }

// ---- folder ---------------------------------------------------------------------------------

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

namespace {

// A folder a sweep may start in without --force: empty but for its lock, or what prepare_dir
// writes before the manifest, which it writes last. A sweep killed before its manifest leaves
// only that (its three folders, still empty, the plan and base-scene copies, a temporary file of
// one of them), and rerunning the same command must start over there, not refuse the folder.
bool folder_is_empty_or_an_unfinished_start(const Paths& p) {
  const auto name_of = [](const std::string& path) { return fs::path(path).filename().string(); };
  const std::string lock = name_of(FolderLock::path_in(p.dir)), plan = name_of(p.plan_copy()), base = name_of(p.base_scene());
  for (const auto& e : fs::directory_iterator(p.dir)) {
    const std::string n = e.path().filename().string();
    if (n == lock || n == plan || n == base) continue;
    if (n.rfind(plan + ".tmp.", 0) == 0 || n.rfind(base + ".tmp.", 0) == 0) continue;  // replace_file's temporary
    const bool own_folder = n == name_of(p.runs_dir()) || n == name_of(p.checkpoints_dir()) || n == name_of(p.settled_dir());
    if (own_folder && e.is_directory() && fs::is_empty(e.path())) continue;
    return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<FolderLock> lock_sweep_folder(const std::string& dir, const std::string& command, bool& created) {
  created = false;
  std::error_code ec;  // a symlink loop, a name too long: refused with the key, not a raw filesystem error
  const auto st = fs::status(dir, ec);
  if (ec && st.type() != fs::file_type::not_found) throw InputError("-o", "\"" + dir + "\"", "cannot be used: " + ec.message());
  if (fs::exists(st) && !fs::is_directory(st)) throw InputError("-o", "\"" + dir + "\"", "exists and is not a folder");
  if (!fs::exists(st)) {
    fs::create_directories(dir, ec);
    if (ec) throw InputError("-o", "\"" + dir + "\"", "cannot be created: " + ec.message());
    created = true;
  }
  return std::make_unique<FolderLock>(dir, command);
}

void prepare_dir(const Plan& plan, const Paths& p, bool force) {
  const std::string shown = "\"" + p.dir + "\"";
  if (fs::exists(p.dir) && !fs::is_directory(p.dir)) throw InputError("-o", shown, "exists and is not a folder");
  if (fs::is_directory(p.dir)) {
    std::optional<Manifest> old;
    try {
      old = read_manifest(p);
    } catch (const InputError&) {
      if (!force) throw;  // damaged: --force rewrites it from this plan below
      std::fprintf(stderr, "gdsweep: note: %s is damaged: rewritten from the plan (--force); stored runs of the plan are kept\n",
                   p.manifest().c_str());
    }
    if (old) {
      if (old->base_hash != hex64(plan.base_hash) && !force) {
        std::string diff;
        try {
          const Scene before = parse_scene_toml(read_text(p.base_scene()), p.base_scene());
          const auto d = scene_differences(before, plan.base);
          for (std::size_t i = 0; i < d.size() && i < 8; ++i) diff += (i ? "; " : "") + d[i];
          if (d.size() > 8) diff += "; ...";
        } catch (const std::exception&) {
          diff = "base scene hash " + old->base_hash + " -> " + hex64(plan.base_hash);
        }
        throw InputError("-o", shown,
                         "holds a sweep of another base scene (" + diff +
                             "); choose another output folder, or pass --force to run this plan into it (the runs of the old plan stay in runs/ "
                             "but leave the summary)");
      }
    } else if (!folder_is_empty_or_an_unfinished_start(p) && !force) {
      throw InputError("-o", shown, "exists and is not a gdsweep sweep folder (no sweep.toml); choose another folder or pass --force");
    }
  }
  for (const auto& d : {p.runs_dir(), p.checkpoints_dir(), p.settled_dir()}) {
    std::error_code ec;  // a path under a file, a folder we may not write: refused, not an I/O error
    fs::create_directories(d, ec);
    if (ec) throw InputError("-o", shown, "cannot be created: " + ec.message());
  }
  if (::access(p.dir.c_str(), W_OK) != 0) throw InputError("-o", shown, "is not writable");
  replace_file(p.plan_copy(), plan.text);
  replace_file(p.base_scene(), plan.base_toml);
  write_manifest(p, make_manifest(plan));
}

// ---- the sweep --------------------------------------------------------------------------------

namespace {

void remove_checkpoints(const Paths& p, const std::string& id) {
  if (!fs::is_directory(p.checkpoints_dir())) return;
  for (const auto& e : fs::directory_iterator(p.checkpoints_dir()))
    if (e.path().filename().string().rfind(id, 0) == 0) fs::remove(e.path());
}

void save_settled_once(const Paths& p, const SettledState& st) {
  const std::string path = p.settled_file(st.key);
  if (!fs::exists(path)) save_settled(st, path);  // (temporary file + rename)
}

long long plan_grains(const Plan& plan, std::uint64_t key) {
  for (const auto& r : plan.runs)
    if (r.valid && r.settle_key == key) return r.scene.particles.count;
  return -1;
}

// The points of a DEM continuation path (sweeps/continuation.hpp): a point's state is its final
// System, handed on in memory, or read back from its run file's /final_state when the point was
// stored by an earlier session (bit-identical: the file holds every double of the state).
class DemPath : public PathPoints {
 public:
  using RunOne = std::function<Outcome(std::size_t, const std::shared_ptr<const System>&)>;
  DemPath(const Plan& plan, const Paths& paths, const std::map<std::string, RunRow>& done, RunOne run_one, Emit emit,
          std::function<bool()> stop)
      : plan_(plan), paths_(paths), done_(done), run_one_(std::move(run_one)), emit_(std::move(emit)), stop_(std::move(stop)) {}

  std::optional<PointEnd> stored(std::size_t i) override {
    const auto it = done_.find(plan_.runs[i].id);
    if (it == done_.end()) return std::nullopt;
    PointEnd e;
    if (it->second.failed()) {
      e.kind = PointEnd::Kind::failed;
      e.reason = it->second.status + ": " + it->second.reason;
    }
    return e;
  }
  std::shared_ptr<const void> load_state(std::size_t i) override {
    try {
      return read_final_state(paths_.run_file(plan_.runs[i].id), plan_.runs[i].scene);
    } catch (const std::exception& e) {
      load_error_ = "the final state of its predecessor " + plan_.runs[i].id + " cannot be read: " + e.what();
      return nullptr;
    }
  }
  PointEnd run(std::size_t i, const std::shared_ptr<const void>& start) override {
    PointEnd e;
    Outcome o;
    if (plan_.runs[i].predecessor >= 0 && !start) {
      o.index = i;
      o.kind = Outcome::Kind::failed;
      o.status = "error";
      o.reason = load_error_.empty() ? "no final state of its predecessor" : load_error_;
    } else {
      o = run_one_(i, std::static_pointer_cast<const System>(start));
    }
    if (o.kind == Outcome::Kind::interrupted) e.kind = PointEnd::Kind::interrupted;
    else if (o.kind == Outcome::Kind::failed || o.result.status == RunStatus::unstable || !o.result.final_state) {
      e.kind = PointEnd::Kind::failed;
      e.reason = o.kind == Outcome::Kind::failed ? o.status + ": " + o.reason : std::string("unstable: ") + o.result.failure.reason;
    } else {
      e.state = o.result.final_state;
    }
    emit_(std::move(o));
    return e;
  }
  void path_ended(std::size_t i, const std::string& reason) override {
    Outcome o;
    o.index = i;
    o.kind = Outcome::Kind::failed;
    o.status = "path_ended";
    o.reason = reason;
    emit_(std::move(o));
  }
  bool stop() override { return stop_(); }
  std::string name(std::size_t i) override {
    const auto& r = plan_.runs[i];
    return r.id + " (" + plan_.continuation.axis + " = " + r.coords[axis_index()].text + ")";
  }

 private:
  std::size_t axis_index() const {
    std::size_t a = 0;
    while (a + 1 < plan_.axes.size() && plan_.axes[a].key != plan_.continuation.axis) ++a;
    return a;
  }
  const Plan& plan_;
  const Paths& paths_;
  const std::map<std::string, RunRow>& done_;
  RunOne run_one_;
  Emit emit_;
  std::function<bool()> stop_;
  std::string load_error_;
};

// The stored run files, read once at the start:
// - a file under an id that is not its own (copied or restored by hand, another plan's) is moved
//   to set_aside/ and the run is done again: it must never pass for that run's result;
// - runs made by another build are reused (a result is a result of the build that made it;
//   `gdsweep status --digest` compares results across builds), said once with the builds, so
//   that a resume after an update of the code does not mix builds without a word.
void check_stored_run_files(const Plan& plan, const Paths& paths) {
  RunFileScan scan;
  load_rows(paths, make_manifest(plan), &scan);
  for (const auto& f : scan.foreign) {
    const std::string to = set_aside_run_file(paths, f.id);
    std::fprintf(stderr, "gdsweep: note: %s is not the run it is filed as: %s; set aside as %s, and the run is done again\n",
                 paths.run_file(f.id).c_str(), f.why.c_str(), to.c_str());
  }
  scan.made_by.erase(build::kGitCommit);
  if (scan.made_by.empty()) return;
  std::size_t n = 0;
  std::string builds;
  for (const auto& [commit, count] : scan.made_by) {
    n += count;
    if (scan.made_by.size() <= 4) builds += (builds.empty() ? "" : ", ") + commit + " (" + std::to_string(count) + ")";
  }
  std::fprintf(stderr,
               "gdsweep: note: %zu stored run(s) were made by another build (%s; this is %s): they are reused as they are; "
               "a new folder runs every point with this build\n",
               n, scan.made_by.size() <= 4 ? builds.c_str() : (std::to_string(scan.made_by.size()) + " builds").c_str(), build::kGitCommit);
}

// The folder, locked and prepared by rank 0: nothing in it is read or written without the lock,
// so a second sweep cannot delete this one's temporaries or interleave store updates.
std::unique_ptr<FolderLock> lock_and_prepare(const Plan& plan, const Paths& paths, const SweepOptions& opt) {
  bool created = false;
  auto lock = lock_sweep_folder(opt.dir, opt.command, created);
  try {
    prepare_dir(plan, paths, opt.force);
  } catch (...) {
    if (created) {  // refused: leave no half-made folder behind
      lock.reset();
      std::error_code ec;
      fs::remove_all(opt.dir, ec);
    }
    throw;
  }
  lock->keep_record();  // (a refused start above puts the previous holder's record back)
  remove_stale_temporaries(paths);
  check_stored_run_files(plan, paths);
  return lock;
}

// The runs still to do, in plan order, with their expected costs.
struct Pending {
  std::vector<std::size_t> todo;
  std::vector<double> cost;
  double cost_todo = 0;
};

// Splits the plan's runs into stored ones (counted in `rep`; their rows stay in `rows`) and
// pending ones. With --retry-failed a failed run's record is deleted and the run is pending.
Pending split_stored_and_pending(const Plan& plan, const Paths& paths, const SweepOptions& opt, std::map<std::string, RunRow>& rows,
                                 SweepReport& rep) {
  const bool root = opt.rank == 0;
  Pending p;
  for (std::size_t i = 0; i < plan.runs.size(); ++i) {
    const std::string& id = plan.runs[i].id;
    auto it = rows.find(id);
    if (it != rows.end() && status_is_done(it->second.status) && !(opt.retry_failed && it->second.failed())) {
      if (root) remove_checkpoints(paths, id);  // left by a kill just after the run was stored
      ++rep.reused;
      rep.failed += it->second.failed() ? 1 : 0;
      continue;
    }
    if (opt.retry_failed && it != rows.end() && it->second.failed() && root && fs::exists(paths.run_file(id)))
      fs::remove(paths.run_file(id));  // --retry-failed: the failed record goes; the run is pending again
    rows.erase(id);
    p.todo.push_back(i);
    p.cost.push_back(plan.runs[i].cost);
    p.cost_todo += plan.runs[i].cost;
  }
  return p;
}

// Tasks: a run each, or, on a continuation plan, a whole path each (never split between
// threads or MPI ranks), with the expected cost of what each has left to run.
struct Tasks {
  std::vector<std::vector<std::size_t>> runs;
  std::vector<bool> is_path;
  std::vector<double> cost;
  void add(std::vector<std::size_t> r, bool path, double c) {
    runs.push_back(std::move(r));
    is_path.push_back(path);
    cost.push_back(c);
  }
};

Tasks make_tasks(const Plan& plan, const Pending& pending) {
  Tasks t;
  if (!plan.continued()) {
    for (std::size_t k = 0; k < pending.todo.size(); ++k) t.add({pending.todo[k]}, false, pending.cost[k]);
    return t;
  }
  const std::set<std::size_t> todo(pending.todo.begin(), pending.todo.end());
  std::set<std::size_t> on_path;
  for (const auto& path : plan.paths) {
    double c = 0;
    for (std::size_t i : path.runs) {
      on_path.insert(i);
      if (todo.count(i)) c += plan.runs[i].cost;
    }
    if (c == 0 && std::none_of(path.runs.begin(), path.runs.end(), [&](std::size_t i) { return todo.count(i) > 0; })) continue;
    t.add(path.runs, true, c);
  }
  for (std::size_t i : pending.todo)
    if (!on_path.count(i)) t.add({i}, false, plan.runs[i].cost);
  return t;
}

// The settled packings already in the folder that the pending runs need (an unreadable or
// foreign one is settled again).
void preload_settled(const Plan& plan, const Paths& paths, const std::vector<std::size_t>& todo, SettledCache& cache) {
  std::set<std::uint64_t> keys;
  for (std::size_t i : todo)
    if (plan.runs[i].valid) keys.insert(plan.runs[i].settle_key);
  for (auto key : keys) {
    const std::string f = paths.settled_file(key);
    if (!fs::exists(f)) continue;
    try {
      const SettledState st = read_settled(f);
      if (st.key == key && st.x_rel.rows() == plan_grains(plan, key)) cache.preload(st);
    } catch (const std::exception&) {
      // unreadable: settle again
    }
  }
}

// One session of a sweep: the pending tasks run on worker threads (run_one, work), every
// outcome is stored on the writer thread (sink), which also draws the progress line (tick).
class SweepSession {
 public:
  using Clock = std::chrono::steady_clock;
  SweepSession(const Plan& plan, const SweepOptions& opt, const Paths& paths, const Manifest& manifest, Clock::time_point t0,
               const Pending& pending, SettledCache& cache, std::map<std::string, RunRow>& rows, SweepReport& rep)
      : plan_(plan), opt_(opt), paths_(paths), manifest_(manifest), t0_(t0), pending_(pending), cache_(cache), rows_(rows), rep_(rep),
        done_before_(rows), root_(opt.rank == 0),
        progress_(root_ ? opt.progress : "none", opt.progress_every_s),
        totals_{rep.total, rep.reused, pending.cost_todo} {
    counts_.done = rep.reused;
    counts_.failed = rep.failed;
    built_done_ = rep.reused;  // (run_sweep rebuilt the store just before)
  }
  // Runs the tasks in `order`; returns how many were skipped because the sweep stopped.
  std::size_t run(const Tasks& tasks, const std::vector<std::size_t>& order, int threads) {
    ScheduleHooks hooks;
    hooks.stop = [this] { return stop_now(); };
    hooks.tick = [this] { tick(); };
    // MPI: tasks are taken from a global counter over the same order on every rank
    const std::size_t skipped = run_tasks(
        order, threads, [&](std::size_t task, const Emit& emit) { work(tasks, task, emit); }, [this](Outcome&& o) { sink(std::move(o)); },
        hooks, opt_.next_task);
    counts_.running = 0;
    progress_.update([this] { return progress_text(); }, true);
    progress_.finish();
    return skipped;
  }

 private:
  bool stop_now() {
    if (stop_.load()) return true;
    if (stop_signalled()) stop_ = true;
    if (opt_.max_walltime_s > 0 && std::chrono::duration<double>(Clock::now() - t0_).count() >= opt_.max_walltime_s) stop_ = true;
    if (opt_.stop && opt_.stop()) stop_ = true;
    return stop_.load();
  }

  // One run on a worker thread: from its settled packing, or from `start` on a continuation path.
  Outcome run_one(std::size_t i, const std::shared_ptr<const System>& start) {
    const PlannedRun& r = plan_.runs[i];
    Outcome o;
    o.index = i;
    if (!r.valid) return failed(std::move(o), "invalid", r.invalid_reason);
    if (opt_.synthetic) {  // a test stand-in: its row is the result
      o.synthetic = opt_.synthetic(r);
      return o;
    }
    ++running_;
    struct Dec { std::atomic<std::size_t>& c; ~Dec() { --c; } } dec{running_};
    std::shared_ptr<const SettledState> st;
    try {
      bool fresh = false;
      st = cache_.get(r.scene, fresh);
      if (fresh) o.new_settled = st;
    } catch (const std::exception& e) {
      return failed(std::move(o), "error", e.what());
    }
    try {
      o.result = run_scene(r.scene, run_options(r, *st, start));
      o.kind = o.result.status == RunStatus::interrupted ? Outcome::Kind::interrupted : Outcome::Kind::result;
    } catch (const IoError&) {
      // a checkpoint could not be written (full disk...): not a property of the run, which must
      // not be stored as failed; the sweep stops with the error and a rerun resumes
      stop_ = true;
      throw;
    } catch (const InputError& e) {
      return failed(std::move(o), "invalid", e.what());
    } catch (const std::exception& e) {
      return failed(std::move(o), "error", e.what());
    }
    return o;
  }
  static Outcome failed(Outcome o, const char* status, std::string reason) {
    o.kind = Outcome::Kind::failed;
    o.status = status;
    o.reason = std::move(reason);
    return o;
  }
  RunOptions run_options(const PlannedRun& r, const SettledState& settled, const std::shared_ptr<const System>& start) {
    RunOptions ro;
    ro.settled = settled;
    ro.label = r.id;
    ro.checkpoint_path = paths_.checkpoint(r.id);
    ro.checkpoint_every_periods = plan_.checkpoint.every_periods;
    ro.checkpoint_every_wall_s = plan_.checkpoint.every_wall_s;
    ro.stop_requested = [this] { return stop_now(); };
    const std::size_t i = static_cast<std::size_t>(&r - plan_.runs.data());  // (r is plan_.runs[i]: run_one)
    ro.on_progress = [this, i](double f) { done_fraction_[i].store(f, std::memory_order_relaxed); };
    ro.start = start;
    ro.keep_final_state = r.path >= 0;
    ro.particles_dir = paths_.particles_dir(r.id);  // (used only when the scene asks for frames)
    if (r.scene.stop.when == StopWhen::answer) ro.answer = analysis::answer_hook();  // the verdict decides the length
    return ro;
  }

  void work(const Tasks& tasks, std::size_t task, const Emit& emit) {
    if (!tasks.is_path[task]) {
      emit(run_one(tasks.runs[task][0], nullptr));
      return;
    }
    DemPath dem(
        plan_, paths_, done_before_, [this](std::size_t i, const std::shared_ptr<const System>& s) { return run_one(i, s); }, emit,
        [this] { return stop_now(); });
    run_path(tasks.runs[task], dem);
  }

  void sink(Outcome&& o) {
    try {
      store_outcome(std::move(o));
    } catch (...) {
      stop_ = true;  // cannot store (full disk...): the running runs checkpoint and return
      throw;
    }
  }
  // On the writer thread: the run's record (result or failure) and its settled packing.
  void store_outcome(Outcome&& o) {
    const PlannedRun& r = plan_.runs[o.index];
    if (o.kind == Outcome::Kind::interrupted) {
      ++rep_.interrupted;
      return;
    }
    if (o.synthetic) write_synthetic_record(paths_, r, *o.synthetic);
    else if (o.kind == Outcome::Kind::result) write_run_record(paths_, r, o.result);
    else write_failed_record(paths_, r, o.status, o.reason);
    if (o.new_settled) save_settled_once(paths_, *o.new_settled);
    remove_checkpoints(paths_, r.id);
    const auto row = read_run_row(paths_.run_file(r.id));
    if (!row) throw h5::Error("the run file " + paths_.run_file(r.id) + " cannot be read back");
    rows_[r.id] = *row;
    ++rep_.ran;
    ++counts_.done;
    counts_.cost_done += r.cost;
    if (row->failed()) {
      ++rep_.failed;
      ++counts_.failed;
    }
    if (opt_.stop_after >= 0 && static_cast<long long>(rep_.ran) >= opt_.stop_after) stop_ = true;
    counts_.running = running_.load();
    done_fraction_[o.index].store(0.0, std::memory_order_relaxed);  // (now in cost_done)
    counts_.cost_running = cost_running();
    progress_.update([this] { return progress_text(); });
    refresh_store();
  }

  void tick() {
    stop_now();
    count_all_ranks();
    counts_.running = running_.load();
    counts_.cost_running = cost_running();
    progress_.update([this] { return progress_text(); });
    try {
      refresh_store();
    } catch (const std::exception&) {
      // (full disk...): the store stays as it was, whole; the final rebuild reports the error
    }
  }
  // store.h5 at most rebuild_every_s behind the run files (sweeps/README.md): rebuilt when a run
  // was stored since the last rebuild and that was at least rebuild_every_s ago, from the stored
  // run's outcome or from the writer's tick (every 0.5 s), so a run stored just after a rebuild
  // is in the store within the interval. Under MPI the other ranks' runs are read from their files.
  void refresh_store() {
    if (!root_ || counts_.done == built_done_) return;
    if (std::chrono::duration<double>(Clock::now() - last_rebuild_).count() < opt_.rebuild_every_s) return;
    const std::size_t done = counts_.done;
    rebuild_store(paths_, manifest_, opt_.ranks > 1 ? load_rows(paths_, manifest_) : rows_, plan_.text);
    last_rebuild_ = Clock::now();
    built_done_ = done;
  }
  // Under MPI each rank stores its own runs: rank 0's progress line counts every rank's from the
  // run files in the folder (stored files only appear whole, by rename), at most once a second.
  void count_all_ranks() {
    if (!root_ || opt_.ranks <= 1) return;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_scan_).count() < 1.0) return;
    last_scan_ = now;
    std::size_t done = rep_.reused;
    double cost_done = 0;
    for (std::size_t i : pending_.todo)
      if (fs::exists(paths_.run_file(plan_.runs[i].id))) {
        ++done;
        cost_done += plan_.runs[i].cost;
      }
    counts_.done = std::max(counts_.done, done);
    counts_.cost_done = std::max(counts_.cost_done, cost_done);
  }
  std::string progress_text() const { return sweep_progress_text(counts_, totals_, progress_.elapsed_s(), progress_.in_place()); }
  // The done part of the running runs' expected cost (their on_progress fractions; a stored run's
  // is reset, being counted in cost_done).
  double cost_running() const {
    double c = 0;
    for (const std::size_t i : pending_.todo) c += done_fraction_[i].load(std::memory_order_relaxed) * plan_.runs[i].cost;
    return c;
  }

  const Plan& plan_;
  const SweepOptions& opt_;
  const Paths& paths_;
  const Manifest& manifest_;
  const Clock::time_point t0_;
  const Pending& pending_;
  SettledCache& cache_;
  std::map<std::string, RunRow>& rows_;  // the stored runs (updated by the writer)
  SweepReport& rep_;
  const std::map<std::string, RunRow> done_before_;  // stored before this session: read by the path tasks
  const bool root_;
  std::atomic<bool> stop_{false};
  std::atomic<std::size_t> running_{0};
  Progress progress_;
  const ProgressTotals totals_;
  ProgressCounts counts_;
  std::unique_ptr<std::atomic<double>[]> done_fraction_{new std::atomic<double>[plan_.runs.size()]()};  // per run, by its worker
  std::size_t built_done_ = 0;  // runs done when store.h5 was last rebuilt
  Clock::time_point last_rebuild_ = Clock::now(), last_scan_ = Clock::now();
};

}  // namespace

SweepReport run_sweep(const Plan& plan, const SweepOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const Paths paths{opt.dir};
  const bool root = opt.rank == 0;
  std::unique_ptr<FolderLock> lock;  // (the lock comes first)
  if (root) lock = lock_and_prepare(plan, paths, opt);
  if (opt.barrier) opt.barrier();
  const Manifest manifest = make_manifest(plan);

  SweepReport rep;
  rep.total = plan.runs.size();
  std::map<std::string, RunRow> rows = load_rows(paths, manifest);
  const Pending pending = split_stored_and_pending(plan, paths, opt, rows, rep);
  const Tasks tasks = make_tasks(plan, pending);
  const std::vector<std::size_t> order = longest_first(tasks.cost);  // the longest expected first
  const int threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  SettledCache cache;
  preload_settled(plan, paths, pending.todo, cache);
  if (root) rebuild_store(paths, manifest, rows, plan.text);
  rep.skipped = SweepSession(plan, opt, paths, manifest, t0, pending, cache, rows, rep).run(tasks, order, threads);
  if (opt.barrier) opt.barrier();
  rows = load_rows(paths, manifest);  // every rank's runs
  if (root) rebuild_store(paths, manifest, rows, plan.text);
  std::size_t failed = 0;
  for (const auto& [id, row] : rows) failed += row.failed() ? 1 : 0;
  rep.ran = rows.size() - rep.reused;  // by every rank
  rep.failed = failed;
  rep.complete = rows.size() == plan.runs.size();
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

// ---- dry run, status ----------------------------------------------------------------------

double ns_per_grain_step(const Paths& p, const Manifest* m) {
  double wall = 0, cost = 0;
  if (m && fs::is_directory(p.runs_dir()))
    for (const auto& r : m->runs) {
      auto row = read_run_row(p.run_file(r.id));
      if (row && std::isfinite(row->num("wall_time_s")) && !row->failed()) {
        wall += row->num("wall_time_s");
        cost += r.cost;
      }
    }
  return cost > 0 ? 1e9 * wall / cost : 30.0;
}

void print_dry_run(const Plan& plan, const Paths& p, int threads, std::ostream& out) {
  const Manifest m = make_manifest(plan);
  const auto rows = fs::is_directory(p.runs_dir()) ? load_rows(p, m) : std::map<std::string, RunRow>{};
  const double ns = ns_per_grain_step(p, &m);
  out << "plan " << plan.name << ": base " << plan.base_spec << " (" << hex64(plan.base_hash) << ")";
  if (!plan.axes.empty()) {
    out << ", axes";
    for (const auto& a : plan.axes) out << " " << a.key << "[" << a.size() << "]";
  }
  out << "\n";
  if (const auto old = read_manifest(p); old && old->base_hash != hex64(plan.base_hash))
    out << "note: " << p.dir << " holds a sweep of another base scene; the sweep would be refused without --force\n";
  out << std::left << std::setw(18) << "id" << std::setw(14) << "geometry";
  for (std::size_t c = 1; c < m.text_columns.size(); ++c) out << std::setw(14) << m.text_columns[c];
  for (const auto& c : m.numeric_columns) out << std::setw(12) << c;
  out << std::setw(12) << "state" << "est. core-s\n";
  std::size_t to_run = 0, invalid = 0;
  double todo_s = 0;
  for (std::size_t i = 0; i < m.runs.size(); ++i) {
    const auto& r = m.runs[i];
    std::string state = "to run";
    if (auto it = rows.find(r.id); it != rows.end()) state = it->second.status;
    else if (!r.valid) { state = "invalid"; ++invalid; }
    else if (fs::exists(p.checkpoint(r.id) + ".a") || fs::exists(p.checkpoint(r.id) + ".b")) state = "checkpoint";
    const double s = r.cost * ns * 1e-9;
    if (!rows.count(r.id) && r.valid) { ++to_run; todo_s += s; }
    out << std::setw(18) << r.id << std::setw(14) << r.geometry;
    for (std::size_t c = 1; c < r.texts.size(); ++c) out << std::setw(14) << r.texts[c];
    for (double v : r.numbers) {
      std::ostringstream os;
      os << std::setprecision(5) << v;
      out << std::setw(12) << os.str();
    }
    out << std::setw(12) << state << std::fixed << std::setprecision(1) << s << std::defaultfloat << "\n";
    if (!r.valid) out << "    " << r.invalid_reason << "\n";
  }
  out << m.runs.size() << " runs";
  if (plan.duplicates) out << " (" << plan.duplicates << " duplicate points merged)";
  out << ": " << rows.size() << " stored, " << to_run << " to run, " << invalid << " invalid\n";
  out << std::setprecision(3) << "estimated cost: " << todo_s << " core-s (" << ns << " ns per grain-step, "
      << (ns == 30.0 ? "default" : "measured from the stored runs") << "), about " << Progress::format_duration(todo_s / std::max(threads, 1))
      << " on " << threads << " thread(s), settling not included\n";
}

namespace {

// A store found behind its run files (a sweep killed between two refreshes) is rebuilt by a
// reader when no sweep holds the folder; a live sweep refreshes it itself within
// rebuild_every_s. Returns how many runs it was behind (0: up to date or left to the sweep).
std::size_t rebuild_store_if_behind(const Paths& p, const Manifest& m, const std::map<std::string, RunRow>& rows, const std::string& command) {
  const std::size_t behind = store_missing_runs(p, m, rows).value_or(0);
  if (behind == 0 || FolderLock::held_by_another(p.dir) || ::access(p.dir.c_str(), W_OK) != 0) return 0;
  try {
    const FolderLock lock(p.dir, command);
    rebuild_store(p, m, load_rows(p, m), read_text(p.plan_copy()));  // (read again under the lock)
  } catch (const FolderBusy&) {
    return 0;  // a sweep started meanwhile: it rebuilds the store at its start
  }
  return behind;
}

}  // namespace

int print_status(const Paths& p, bool digest, std::ostream& out) {
  const auto m = read_manifest(p);
  if (!m) throw InputError("DIR", "\"" + p.dir + "\"", "is not a gdsweep sweep folder (no sweep.toml)");
  RunFileScan scan;
  const auto rows = load_rows(p, *m, &scan);
  const bool live = FolderLock::held_by_another(p.dir);  // a sweep is running in the folder
  std::size_t ok = 0, failed = 0, ck = 0, pending = 0;
  for (const auto& r : m->runs) {
    auto it = rows.find(r.id);
    if (it != rows.end()) (it->second.failed() ? failed : ok)++;
    else if (fs::exists(p.checkpoint(r.id) + ".a") || fs::exists(p.checkpoint(r.id) + ".b")) ++ck;
    else ++pending;
  }
  std::size_t orphans = 0;
  if (fs::is_directory(p.runs_dir())) {
    std::set<std::string> ids;
    for (const auto& r : m->runs) ids.insert(r.id + ".h5");
    for (const auto& e : fs::directory_iterator(p.runs_dir()))
      if (e.path().extension() == ".h5" && !ids.count(e.path().filename().string())) ++orphans;
  }
  out << "sweep " << m->name << " in " << p.dir << ": " << m->runs.size() << " runs: " << ok << " done, " << failed << " failed, ";
  if (live) out << ck << " running (with a checkpoint), " << pending << " running or pending; a sweep holds the folder now ("
                << FolderLock::describe_holder(p.dir) << ")\n";
  else out << ck << " interrupted (checkpointed), " << pending << " pending\n";
  if (orphans) out << orphans << " stored run(s) not in the current plan (kept in runs/, not in the summary)\n";
  for (const auto& f : scan.foreign)
    out << "  not counted: " << p.run_file(f.id) << " is not the run it is filed as (" << f.why << "); the next sweep sets it aside and does the run again\n";
  for (const auto& r : m->runs)
    if (auto it = rows.find(r.id); it != rows.end() && it->second.failed())
      out << "  failed " << r.id << " (" << r.geometry << "): " << it->second.status << ": " << it->second.reason << "\n";
  // a refined sweep plans its next level from the results of the last one (sweeps/refine.hpp)
  const bool more_levels = !m->refine_axes.empty() && !m->refine_final;
  if (!m->refine_axes.empty())
    out << "refinement " << m->refine_axes[0] << " x " << m->refine_axes[1] << ": level " << m->refine_level << " of " << m->refine_levels << " planned"
        << (m->refine_final ? " (the last)" : "; the next level is planned from its results") << "\n";
  out << (ok + failed == m->runs.size() && !more_levels ? "complete" : live ? "incomplete: a sweep is running" : "incomplete: rerun the same gdsweep sweep command to continue") << "\n";
  if (!live)
    if (const std::size_t behind = rebuild_store_if_behind(p, *m, rows, "gdsweep status " + p.dir))
      out << "store.h5 was behind the run files (" << behind << " run(s)): rebuilt from them\n";
  if (fs::exists(p.store())) {
    out << "store: " << p.store() << "\n";
    if (digest) {
      const std::string d = store_digest(p.store());  // (may refuse the store: no half line)
      out << "result digest: " << d << "\n";
    }
  }
  return 0;
}

void print_results_guide(const Paths& p, std::ostream& out) {
  const auto m = read_manifest(p);
  if (!m) return;
  const auto rows = load_rows(p, *m);
  std::size_t failed = 0;
  for (const auto& [id, row] : rows) failed += row.failed() ? 1 : 0;
  const int cu = m->column("U_r"), cf = m->column("f");
  out << "results (" << rows.size() - failed << " runs with results, " << failed << " failed):\n"
      << "  store           " << p.store() << "  (per-run summary and maps; HDF5)\n"
      << "  per-run table   gdsweep status " << p.dir << " --runs  (eta, m/m_p, A_G/g, chaos verdict)\n"
      << "  maps, figures   gdsweep maps " << p.dir << "  (writes " << p.maps_dir() << "/*.csv, maps.png and response_f*.png)\n"
      << "  Python          gdsweep.open_sweep(\"" << p.dir << "\")  (README: Python access)\n";
  for (const auto& r : m->runs) {
    const auto it = rows.find(r.id);
    if (it == rows.end() || !it->second.failed()) continue;
    char where[96];
    std::snprintf(where, sizeof where, "%s, U/r = %.3g, f = %.3g Hz", r.geometry.c_str(),
                  cu >= 0 ? r.numbers[static_cast<std::size_t>(cu)] : NAN, cf >= 0 ? r.numbers[static_cast<std::size_t>(cf)] : NAN);
    out << "  failed          " << r.id << " (" << where << "): " << it->second.status << ": " << it->second.reason << "\n";
  }
}

// `gdsweep status DIR --runs`: one line per planned run, in plan order.
void print_run_table(const Paths& p, std::ostream& out) {
  const auto m = read_manifest(p);
  if (!m) throw InputError("DIR", "\"" + p.dir + "\"", "is not a gdsweep sweep folder (no sweep.toml)");
  const auto rows = load_rows(p, *m);
  const int cu = m->column("U_r"), cf = m->column("f");
  // Fixed columns, then every run column with a heading (sweeps/run_columns.hpp), text last.
  auto cell = [](const std::string& v, std::size_t w) { return std::string(w > v.size() ? w - v.size() : 0, ' ') + v; };
  auto number = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v);
    return std::string(b);
  };
  std::vector<std::size_t> shown;
  for (std::size_t c = 0; c < kRunColumnCount; ++c)
    if (kRunColumns[c].heading && kRunColumns[c].kind == ColumnKind::number) shown.push_back(c);
  for (std::size_t c = 0; c < kRunColumnCount; ++c)
    if (kRunColumns[c].heading && kRunColumns[c].kind == ColumnKind::text) shown.push_back(c);
  auto width = [&](std::size_t c) { return std::max<std::size_t>(std::strlen(kRunColumns[c].heading), 9); };
  char head[128];
  std::snprintf(head, sizeof head, "%-16s  %-10s %6s %6s  %-15s", "id", "geometry", "U/r", "f_Hz", "status");
  out << head;
  for (const std::size_t c : shown) out << "  " << (kRunColumns[c].kind == ColumnKind::text ? std::string(kRunColumns[c].heading) : cell(kRunColumns[c].heading, width(c)));
  out << "\n";
  for (const auto& r : m->runs) {
    const auto it = rows.find(r.id);
    const RunRow* row = it == rows.end() ? nullptr : &it->second;
    char line[128];
    std::snprintf(line, sizeof line, "%-16s  %-10s %6.3g %6.3g  %-15s", r.id.c_str(), r.geometry.c_str(),
                  cu >= 0 ? r.numbers[static_cast<std::size_t>(cu)] : NAN, cf >= 0 ? r.numbers[static_cast<std::size_t>(cf)] : NAN,
                  row ? row->status.c_str() : "pending");
    out << line;
    for (const std::size_t c : shown) {
      if (kRunColumns[c].kind == ColumnKind::number) {
        out << "  " << cell(number(row ? row->numbers[c] : NAN), width(c));
        continue;
      }
      std::string v = row ? row->texts[c] : "";
      if (c == run_column("chaos_verdict") && row && v == "periodic" && row->num("chaos_period") > 0)
        v += " " + std::to_string(static_cast<int>(row->num("chaos_period")));
      out << "  " << v;
    }
    out << "\n";
  }
}

}  // namespace gds::sweep
