#pragma once
// Progress of long work on a stream (a run's steps, a sweep's runs): one line redrawn in place
// on a terminal, whole lines at a slower pace otherwise (batch logs). Throttled, so callers may
// ask often; what the line says is the caller's.
#include <chrono>
#include <cstdio>
#include <string>

namespace gds {

class Progress {
 public:
  /// `mode`: "auto" (in place on a terminal, lines otherwise), "bar" (in place), "lines", "none".
  /// Lines are drawn at most every `lines_every_s`, in-place redraws at most every 0.5 s.
  Progress(const std::string& mode, double lines_every_s, std::FILE* out = stderr);
  bool in_place() const { return in_place_; }
  /// Seconds since this reporter was made.
  double elapsed_s() const;
  /// Draws `text()` when forced, on the first call, or when the last draw is old enough; the
  /// text is only made when drawn.
  template <class Text>
  void update(Text&& text, bool force = false) {
    if (due(force)) draw(text());
  }
  /// Ends an in-place line (the next output starts on a line of its own).
  void finish();
  /// "42s", "3m07s", "2h05m"; "?" for an unknown (non-finite or negative) duration.
  static std::string format_duration(double s);

 private:
  bool due(bool force);
  void draw(const std::string& text);
  bool enabled_, in_place_;
  double every_;
  std::FILE* out_;
  std::chrono::steady_clock::time_point start_, last_;
  bool drawn_ = false;
};

}  // namespace gds
