#include "sweeps/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace gds::sweep {

Progress::Progress(std::size_t total, std::size_t done_at_start, double cost_todo, const std::string& mode, std::FILE* out, double line_every_s)
    : total_(total), done0_(done_at_start), cost_todo_(cost_todo), out_(out), every_(line_every_s) {
  enabled_ = mode != "none";
  bar_ = mode == "bar" || (mode == "auto" && isatty(fileno(out)) == 1);
  start_ = last_ = std::chrono::steady_clock::now();
}

std::string Progress::format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long long t = static_cast<long long>(std::llround(s));
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%lldh%02lldm", t / 3600, (t % 3600) / 60);
  else if (t >= 60) std::snprintf(buf, sizeof buf, "%lldm%02llds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%llds", t);
  return buf;
}

std::string Progress::line(const ProgressCounts& c) const {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double eta = NAN;
  if (c.cost_done > 0) eta = elapsed * std::max(0.0, cost_todo_ - c.cost_done) / c.cost_done;
  if (c.done >= total_) eta = 0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%zu/%zu runs done (%zu reused), %zu running, %zu failed, elapsed %s, ETA %s", c.done, total_, done0_, c.running,
                c.failed, format_duration(elapsed).c_str(), format_duration(eta).c_str());
  return buf;
}

void Progress::update(const ProgressCounts& c, bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (!force && printed_ && since < (bar_ ? 0.5 : every_)) return;
  last_ = now;
  printed_ = true;
  if (bar_) {
    const int width = 30;
    const double frac = total_ ? static_cast<double>(c.done) / static_cast<double>(total_) : 1.0;
    const int fill = static_cast<int>(frac * width);
    std::string bar(static_cast<std::size_t>(fill), '#');
    bar.resize(width, '.');
    std::fprintf(out_, "\r[%s] %3.0f%% %s   ", bar.c_str(), 100.0 * frac, line(c).c_str());
  } else {
    std::fprintf(out_, "gdsweep sweep: %s\n", line(c).c_str());
  }
  std::fflush(out_);
}

void Progress::finish(const ProgressCounts& c) {
  if (!enabled_) return;
  update(c, true);
  if (bar_) std::fprintf(out_, "\n");
  std::fflush(out_);
}

}  // namespace gds::sweep
