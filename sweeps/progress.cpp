#include "sweeps/progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/run/progress.hpp"

namespace gds::sweep {

std::string sweep_progress_text(const ProgressCounts& c, const ProgressTotals& t, double elapsed_s, bool bar) {
  // the rate from the work done in this session: finished runs and the done part of the running
  // ones (a first run of a long sweep would otherwise give no ETA until it ends)
  double eta = NAN;
  const double done = c.cost_done + c.cost_running;
  if (done > 0) eta = elapsed_s * std::max(0.0, t.cost_todo - done) / done;
  if (c.done >= t.total) eta = 0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%zu/%zu runs done (%zu reused), %zu running, %zu failed, elapsed %s, ETA %s", c.done, t.total, t.done_at_start,
                c.running, c.failed, Progress::format_duration(elapsed_s).c_str(), Progress::format_duration(eta).c_str());
  if (!bar) return std::string("gdsweep sweep: ") + buf;
  const int width = 30;
  const double frac = t.total ? static_cast<double>(c.done) / static_cast<double>(t.total) : 1.0;
  std::string drawn(static_cast<std::size_t>(frac * width), '#');
  drawn.resize(width, '.');
  char head[64];
  std::snprintf(head, sizeof head, "[%s] %3.0f%% ", drawn.c_str(), 100.0 * frac);
  return head + std::string(buf);
}

}  // namespace gds::sweep
