#include "engine/run/progress.hpp"

#include <unistd.h>

#include <cmath>

namespace gds {

Progress::Progress(const std::string& mode, double lines_every_s, std::FILE* out)
    : enabled_(mode != "none"),
      in_place_(mode == "bar" || (mode == "auto" && isatty(fileno(out)) == 1)),
      every_(lines_every_s),
      out_(out),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

double Progress::elapsed_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

bool Progress::due(bool force) {
  if (!enabled_) return false;
  const auto now = std::chrono::steady_clock::now();
  if (!force && drawn_ && std::chrono::duration<double>(now - last_).count() < (in_place_ ? 0.5 : every_)) return false;
  last_ = now;
  drawn_ = true;
  return true;
}

void Progress::draw(const std::string& text) {
  // the trailing blanks clear what a longer previous line left on the terminal
  if (in_place_) std::fprintf(out_, "\r%s   ", text.c_str());
  else std::fprintf(out_, "%s\n", text.c_str());
  std::fflush(out_);
}

void Progress::finish() {
  if (!enabled_) return;
  if (in_place_) std::fprintf(out_, "\n");
  std::fflush(out_);
}

std::string Progress::format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long long t = std::llround(s);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%lldh%02lldm", t / 3600, (t % 3600) / 60);
  else if (t >= 60) std::snprintf(buf, sizeof buf, "%lldm%02llds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%llds", t);
  return buf;
}

}  // namespace gds
