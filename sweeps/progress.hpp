#pragma once
// Sweep progress on stderr: a bar redrawn in place on a terminal, plain periodic lines otherwise
// (batch logs). Runs done / total, running, failed, elapsed and ETA (from the expected costs of
// what is left and the rate measured in this session).
#include <chrono>
#include <cstdio>
#include <string>

namespace gds::sweep {

struct ProgressCounts {
  std::size_t done = 0;     // stored (including those found done at start)
  std::size_t running = 0;
  std::size_t failed = 0;
  double cost_done = 0;     // expected cost of the runs finished in this session
};

class Progress {
 public:
  // `mode`: "auto" (bar on a TTY, lines otherwise), "bar", "lines", "none".
  Progress(std::size_t total, std::size_t done_at_start, double cost_todo, const std::string& mode = "auto", std::FILE* out = stderr,
           double line_every_s = 30.0);
  void update(const ProgressCounts& c, bool force = false);
  void finish(const ProgressCounts& c);
  static std::string format_duration(double s);

 private:
  std::string line(const ProgressCounts& c) const;
  std::size_t total_, done0_;
  double cost_todo_;
  bool bar_ = false, enabled_ = true;
  std::FILE* out_;
  double every_;
  std::chrono::steady_clock::time_point start_, last_;
  bool printed_ = false;
};

}  // namespace gds::sweep
