// A refined sweep on the synthetic response (refine_synthetic.hpp), as a process that can be
// killed (test_refine_kill.py): refine_driver PLAN DIR THREADS SLEEP_MS LOG. Each run appends
// "run <id>" to LOG before it is computed, and "rerun <id>" when that run is stored already (a
// stored point run again: what the test forbids). Exit 0: the refinement is complete; 5: stopped.
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "engine/common/input_error.hpp"
#include "refine_synthetic.hpp"
#include "sweeps/refine.hpp"

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: refine_driver PLAN DIR THREADS SLEEP_MS LOG\n");
    return 2;
  }
  using namespace gds::sweep;
  try {
    const Plan plan = load_plan(argv[1]);
    const Paths paths{argv[2]};
    synthetic::Response resp;
    resp.sleep_ms = std::atoi(argv[4]);
    const int log = ::open(argv[5], O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (log < 0) return 4;
    SweepOptions o;
    o.dir = argv[2];
    o.threads = std::atoi(argv[3]);
    o.progress = "none";
    o.synthetic = [&](const PlannedRun& r) {
      const std::string line = (std::filesystem::exists(paths.run_file(r.id)) ? "rerun " : "run ") + r.id + "\n";
      (void)!::write(log, line.data(), line.size());  // (one write: whole lines under O_APPEND)
      return resp(r);
    };
    const RefineReport rep = run_refined_sweep(plan, o);
    std::printf("level %d of %d, %zu runs, %zu run now%s\n", rep.level, rep.levels, rep.sweep.total, rep.sweep.ran, rep.sweep.complete ? ", complete" : "");
    return rep.sweep.complete ? 0 : 5;
  } catch (const gds::InputError& e) {
    std::fprintf(stderr, "refine_driver: %s\n", e.what());
    return 2;
  }
}
