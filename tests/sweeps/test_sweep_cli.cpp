// The sweep commands as a user runs them: bad plans, --dry-run, status, maps, and interruptions:
// SIGINT (clean stop, resume message, exit 5) and SIGKILL at several points, each resumed to a
// store whose result content is identical to that of an uninterrupted sweep.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "engine/output/h5.hpp"
#include "sweeps/lock.hpp"
#include "sweeps/store.hpp"
#include "tiny.hpp"

namespace fs = std::filesystem;
using namespace gds::sweep;

namespace {

struct Proc {
  pid_t pid = -1;
  std::string out_path, err_path;
};

Proc spawn(const std::vector<std::string>& args, const std::string& tag) {
  Proc p;
  p.out_path = tiny::fresh_dir(tag + ".out");
  p.err_path = tiny::fresh_dir(tag + ".err");
  p.pid = fork();
  if (p.pid == 0) {
    std::freopen(p.out_path.c_str(), "w", stdout);
    std::freopen(p.err_path.c_str(), "w", stderr);
    std::vector<char*> argv;
    std::string bin = GDSWEEP_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  return p;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Exit code, or 128 + signal.
int wait_for(const Proc& p) {
  int st = 0;
  waitpid(p.pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

struct Result {
  int code;
  std::string out, err;
};

Result run(const std::vector<std::string>& args, const std::string& tag = "cmd") {
  const Proc p = spawn(args, tag);
  const int code = wait_for(p);
  return {code, slurp(p.out_path), slurp(p.err_path)};
}

std::string write_plan(const std::string& name, const std::string& text) {
  const std::string path = tiny::fresh_dir(name + ".toml");
  std::ofstream(path) << text;
  return path;
}

class SweepCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    plan_path = write_plan("cli_plan", tiny::plan());
    reference = tiny::fresh_dir("cli_reference");
    const auto r = run({"sweep", plan_path, "-o", reference, "--threads", "2", "--progress", "lines"});
    ASSERT_EQ(r.code, 0) << r.err;
    reference_digest = store_digest(Paths{reference}.store());
  }
  static std::string plan_path, reference, reference_digest;
};
std::string SweepCli::plan_path, SweepCli::reference, SweepCli::reference_digest;

// Every run file and the store are complete, readable HDF5 files.
void expect_readable(const std::string& dir) {
  const Paths p{dir};
  if (fs::exists(p.store())) {
    EXPECT_NO_THROW(store_digest(p.store())) << "store.h5 unreadable";
  }
  if (fs::is_directory(p.runs_dir()))
    for (const auto& e : fs::directory_iterator(p.runs_dir())) {
      if (e.path().string().find(".tmp.") != std::string::npos) continue;  // a killed writer's temporary, never renamed
      EXPECT_TRUE(read_run_row(e.path().string()).has_value()) << e.path();
    }
}

}  // namespace

TEST_F(SweepCli, BadPlanIsExitTwoNamingTheKey) {
  const auto r = run({"sweep", write_plan("bad", tiny::plan("\"contact.muu\" = [0.1]\n")), "-o", tiny::fresh_dir("bad_out")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("axes.contact.muu"), std::string::npos) << r.err;
  const auto e = run({"sweep", write_plan("empty", tiny::plan("\"contact.mu\" = []\n")), "-o", tiny::fresh_dir("bad_out2")});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("at least one value"), std::string::npos) << e.err;
}

TEST_F(SweepCli, DryRunListsRunsAndCostAndWritesNothing) {
  const std::string dir = tiny::fresh_dir("dry");
  const auto r = run({"sweep", plan_path, "-o", dir, "--dry-run", "--threads", "2"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("8 runs: 0 stored, 8 to run"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("estimated cost"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir));
  // on a finished folder: everything stored, the estimate measured from the runs
  const auto d = run({"sweep", plan_path, "-o", reference, "--dry-run"});
  EXPECT_NE(d.out.find("8 stored, 0 to run"), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("measured"), std::string::npos) << d.out;
}

TEST_F(SweepCli, StatusAndMaps) {
  const auto s = run({"status", reference, "--digest"});
  EXPECT_EQ(s.code, 0);
  EXPECT_NE(s.out.find("8 done, 0 failed"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("result digest: " + reference_digest), std::string::npos) << s.out;
  const std::string dir = tiny::fresh_dir("maps");
  fs::copy(reference, dir, fs::copy_options::recursive);
  const auto m = run({"maps", dir, "--no-plot"});
  EXPECT_EQ(m.code, 0) << m.err;
  EXPECT_TRUE(fs::exists(dir + "/maps/flat.csv"));
  EXPECT_TRUE(fs::exists(dir + "/maps/obstacles.csv"));
  EXPECT_EQ(store_digest(Paths{dir}.store()), reference_digest);  // maps rebuilt from the same runs
  EXPECT_EQ(run({"status", tiny::fresh_dir("nothing")}).code, 2);
  // --runs: a header and one line per planned run, each with its stored status
  const auto t = run({"status", reference, "--runs"});
  EXPECT_EQ(t.code, 0);
  std::istringstream lines(t.out);
  std::string line;
  std::getline(lines, line);
  EXPECT_NE(line.find("chaos verdict"), std::string::npos) << t.out;
  int completed = 0;
  while (std::getline(lines, line) && !line.empty()) completed += line.find(" completed ") != std::string::npos;
  EXPECT_EQ(completed, 8) << t.out;
}

// The end of a sweep tells the user what they got (issue 15): the store, the per-run table, the
// maps and figures, Python access, and each failed run with its reason.
TEST_F(SweepCli, TheEndOfASweepSaysWhereTheResultsAreAndWhichRunsFailed) {
  const std::string dir = tiny::fresh_dir("cli_guide");
  const std::string plan = std::string("name = \"guide\"\nbase = \"flat\"\n") + tiny::kSet +
                           "\n[axes]\ngeometry = [\"flat\"]\nU_r = [0.5]\nf = [15.0]\n"
                           "[[points]]\nU_r = 1.0\nf = 15.0\n\"time.transient\" = 0.5\n";
  const auto r = run({"sweep", write_plan("guide", plan), "-o", dir, "--threads", "1", "--progress", "none"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("results (1 runs with results, 1 failed)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gdsweep status " + dir + " --runs"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gdsweep maps " + dir), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gdsweep.open_sweep(\"" + dir + "\")"), std::string::npos) << r.out;
  const auto failed = r.out.find("failed          ");
  ASSERT_NE(failed, std::string::npos) << r.out;
  const std::string line = r.out.substr(failed, r.out.find('\n', failed) - failed);
  EXPECT_NE(line.find("U/r = 1"), std::string::npos) << line;
  EXPECT_NE(line.find("invalid: "), std::string::npos) << line;
  EXPECT_NE(line.find("time.transient"), std::string::npos) << line;
  // the tiny runs (0.2 s, 0.05 s transient) are shorter than the run-time/error study validated:
  // said at the start, and carried by the maps (attribute, count per cell, `gdsweep maps` output)
  EXPECT_NE(r.err.find("note: 1 of 2 runs are below the validated run length or step: 2 measured periods (validated: >= 15)"),
            std::string::npos) << r.err;
  const auto m = run({"maps", dir, "--no-plot"});
  EXPECT_EQ(m.code, 0) << m.err;
  // (the invalid point sets time.transient: its own map slice, with no run)
  EXPECT_NE(m.out.find("warning: map flat,time.transient=0.05: 1 of 1 runs below the validated run length"), std::string::npos) << m.out;
  gds::h5::File store(Paths{dir}.store(), gds::h5::File::Mode::read);
  EXPECT_NE(store.root().open_group("maps/flat,time.transient=0.05").attr_string("warning").find("a 0.05 s transient (validated: >= 0.2 s)"), std::string::npos);
}

TEST_F(SweepCli, SigintStopsCleanlyAndResumesToTheSameStore) {
  const std::string dir = tiny::fresh_dir("sigint");
  const Proc p = spawn({"sweep", plan_path, "-o", dir, "--threads", "1", "--progress", "lines"}, "sigint");
  // wait until at least one run is stored, then interrupt
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    if (fs::is_directory(dir + "/runs") && !fs::is_empty(dir + "/runs")) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(p.pid, SIGINT);
  const int code = wait_for(p);
  const std::string err = slurp(p.err_path);
  // A sweep that finished first would leave the interrupt untested: that is a failure of the
  // test's set-up (one thread, signalled after the first of 8 runs is stored), not a skip.
  ASSERT_NE(code, 0) << "the sweep finished before the signal: the interrupt was not tested";
  EXPECT_EQ(code, 5) << err;
  EXPECT_NE(err.find("Resume with the same command"), std::string::npos) << err;
  expect_readable(dir);
  const auto r = run({"sweep", plan_path, "-o", dir, "--threads", "2", "--progress", "none"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("reused"), std::string::npos);
  EXPECT_EQ(store_digest(Paths{dir}.store()), reference_digest);
}

TEST_F(SweepCli, SigkillAtSeveralPointsNeverLeavesAnUnreadableFile) {
  const std::string dir = tiny::fresh_dir("sigkill");
  // Kill moments by state, not by clock (a fast machine would otherwise finish first): 150 ms
  // after the start (settling, first checkpoints), and once 1, 3 and 5 of the 8 run files exist.
  // Each kill must land on a running sweep: the process dies of SIGKILL, never exits by itself.
  auto stored_runs = [&] {
    int n = 0;
    if (fs::is_directory(dir + "/runs"))
      for (const auto& e : fs::directory_iterator(dir + "/runs")) n += e.path().extension() == ".h5";
    return n;
  };
  for (int stored_before_kill : {0, 1, 3, 5}) {
    const int before = stored_runs();
    const Proc p = spawn({"sweep", plan_path, "-o", dir, "--threads", "2", "--progress", "none"}, "sigkill");
    if (stored_before_kill == 0) std::this_thread::sleep_for(std::chrono::milliseconds(150));
    const auto t0 = std::chrono::steady_clock::now();
    const int target = stored_before_kill == 0 ? 0 : std::max(stored_before_kill, before + 1);
    while (stored_runs() < target && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    kill(p.pid, SIGKILL);
    EXPECT_EQ(wait_for(p), 128 + SIGKILL) << "the sweep ended before the kill (" << stored_runs() << " runs stored): the kill was not tested";
    expect_readable(dir);
  }
  EXPECT_LT(stored_runs(), 8) << "every run was stored before the last kill";
  const auto r = run({"sweep", plan_path, "-o", dir, "--threads", "2", "--progress", "none"});
  EXPECT_EQ(r.code, 0) << r.err;
  expect_readable(dir);
  EXPECT_EQ(store_digest(Paths{dir}.store()), reference_digest);
}

// A sweep killed while it prepares its folder, before it writes the manifest (sweep.toml, last),
// leaves empty runs/ checkpoints/ settled/, the plan and base-scene copies and perhaps a temporary
// of one of them. The same command must then run (the SIGKILL test hit this window once, under
// ASan on a busy machine, and the rerun was refused); a folder with anything else stays refused.
TEST_F(SweepCli, AFolderLeftByAKillBeforeTheManifestIsResumed) {
  const std::string dir = tiny::fresh_dir("cli_killed_start");
  const Paths p{dir};
  for (const auto& d : {p.runs_dir(), p.checkpoints_dir(), p.settled_dir()}) fs::create_directories(d);
  std::ofstream(p.plan_copy()) << "half a plan";
  std::ofstream(p.base_scene() + ".tmp.12345") << "half a scene";
  const auto r = run({"sweep", plan_path, "-o", dir, "--threads", "2", "--progress", "none"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(store_digest(p.store()), reference_digest);

  const std::string foreign = tiny::fresh_dir("cli_killed_start_foreign");
  fs::create_directories(Paths{foreign}.runs_dir());
  std::ofstream(Paths{foreign}.runs_dir() + "/mine.h5") << "not ours";
  const auto f = run({"sweep", plan_path, "-o", foreign, "--threads", "2", "--progress", "none"});
  EXPECT_EQ(f.code, 2);
  EXPECT_NE(f.err.find("not a gdsweep sweep folder"), std::string::npos) << f.err;
}

TEST_F(SweepCli, ConflictingBaseIsRefusedWithAClearMessage) {
  const std::string dir = tiny::fresh_dir("cli_conflict");
  fs::copy(reference, dir, fs::copy_options::recursive);
  std::string other = tiny::plan();
  other.replace(other.find("\"particles.count\" = 20"), 22, "\"particles.count\" = 21");
  const auto r = run({"sweep", write_plan("other", other), "-o", dir, "--dry-run"});
  EXPECT_NE(r.out.find("would be refused without --force"), std::string::npos) << r.out;
  const auto s = run({"sweep", write_plan("other2", other), "-o", dir, "--max-walltime", "0.001"});
  EXPECT_EQ(s.code, 2);
  EXPECT_NE(s.err.find("particles.count 20 -> 21"), std::string::npos) << s.err;
}

// Concurrent use: one writer per folder. A folder whose lock is held (here by this test process)
// refuses `sweep` and `maps` with exit 6 and the holder's PID, and nothing in it changes.
TEST_F(SweepCli, BusyFolderIsRefusedNamingTheHolderAndLeftUntouched) {
  const std::string dir = tiny::fresh_dir("cli_busy");
  fs::copy(reference, dir, fs::copy_options::recursive);
  const std::string store_before = slurp(Paths{dir}.store());
  {
    const FolderLock held(dir, "the test");
    const std::string pid = "pid " + std::to_string(getpid());
    const auto s = run({"sweep", plan_path, "-o", dir, "--progress", "none"});
    EXPECT_EQ(s.code, kExitBusy) << s.err;
    EXPECT_NE(s.err.find(pid), std::string::npos) << s.err;
    EXPECT_NE(s.err.find("the test"), std::string::npos) << s.err;
    const auto m = run({"maps", dir});
    EXPECT_EQ(m.code, kExitBusy) << m.err;
    EXPECT_NE(m.err.find(pid), std::string::npos) << m.err;
    EXPECT_EQ(slurp(Paths{dir}.store()), store_before);
  }
  const auto r = run({"sweep", plan_path, "-o", dir, "--progress", "none"});  // released: resumes
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(store_digest(Paths{dir}.store()), reference_digest);
}

// Two sweeps started together on one new folder: exactly one runs, the other is refused (6),
// and the store equals the uninterrupted reference.
TEST_F(SweepCli, TwoSweepsAtOnceOneRunsOneIsRefused) {
  const std::string dir = tiny::fresh_dir("cli_race");
  const Proc a = spawn({"sweep", plan_path, "-o", dir, "--threads", "1", "--progress", "none"}, "race_a");
  const Proc b = spawn({"sweep", plan_path, "-o", dir, "--threads", "1", "--progress", "none"}, "race_b");
  const int ca = wait_for(a), cb = wait_for(b);
  EXPECT_EQ(std::min(ca, cb), 0) << slurp(a.err_path) << slurp(b.err_path);
  EXPECT_EQ(std::max(ca, cb), kExitBusy) << slurp(a.err_path) << slurp(b.err_path);
  EXPECT_NE((ca ? slurp(a.err_path) : slurp(b.err_path)).find("is in use by another gdsweep process"), std::string::npos);
  EXPECT_EQ(store_digest(Paths{dir}.store()), reference_digest);
}

// A holder killed with SIGKILL does not keep the lock: the kernel drops a dead process's flock.
TEST(SweepLock, AKilledHolderDoesNotKeepTheLock) {
  const std::string dir = tiny::fresh_dir("lock_killed");
  fs::create_directories(dir);
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  if (child == 0) {
    const FolderLock l(dir, "child");
    const char c = 'x';
    (void)!write(ready[1], &c, 1);
    pause();
    _exit(0);
  }
  char c;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  try {
    const FolderLock l(dir, "parent");
    ADD_FAILURE() << "the lock held by the child was taken";
  } catch (const FolderBusy& e) {
    EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(child)), std::string::npos) << e.what();
  }
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  {
    FolderLock l(dir, "parent");  // the dead child's lock is taken over, its record replaced
    EXPECT_NE(FolderLock::describe_holder(dir).find("parent"), std::string::npos);
    l.keep_record();  // (a holder that did its work keeps its record)
  }
  EXPECT_NE(FolderLock::describe_holder(dir).find("parent"), std::string::npos);
  const std::string kept = FolderLock::describe_holder(dir);
  { const FolderLock refused(dir, "refused"); }  // a holder that ends without its work (an error) puts the record back
  EXPECT_EQ(FolderLock::describe_holder(dir), kept);
}
