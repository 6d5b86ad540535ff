#pragma once
// What the sweep's progress line says (drawn by gds::Progress, engine/run/progress.hpp): runs done /
// total, running, failed, elapsed and ETA (from the expected costs of what is left and the rate
// measured in this session, the finished runs and the done part of the running ones), after a bar
// when the line is redrawn in place.
#include <cstddef>
#include <string>

namespace gds::sweep {

struct ProgressCounts {
  std::size_t done = 0;     // stored (including those found done at start)
  std::size_t running = 0;
  std::size_t failed = 0;
  double cost_done = 0;     // expected cost of the runs finished in this session
  double cost_running = 0;  // the part of the running runs' expected cost already done
};

struct ProgressTotals {
  std::size_t total = 0;          // runs in the plan
  std::size_t done_at_start = 0;  // found stored (reused)
  double cost_todo = 0;           // expected cost of the rest
};

std::string sweep_progress_text(const ProgressCounts& c, const ProgressTotals& t, double elapsed_s, bool bar);

}  // namespace gds::sweep
