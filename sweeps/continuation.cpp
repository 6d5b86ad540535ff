#include "sweeps/continuation.hpp"

namespace gds::sweep {

std::size_t run_path(const std::vector<std::size_t>& points, PathPoints& p) {
  std::size_t ran = 0;
  std::shared_ptr<const void> state;  // the predecessor's final state (nullptr at the start)
  bool state_pending = false;         // the predecessor is stored: load its state when needed
  std::size_t last = 0;
  std::string ended;                  // non-empty once a point failed
  for (std::size_t k = 0; k < points.size(); ++k) {
    const std::size_t pt = points[k];
    const auto before = p.stored(pt);
    if (!ended.empty()) {
      if (!before) p.path_ended(pt, ended);
      continue;
    }
    if (before) {
      if (before->kind == PointEnd::Kind::failed) ended = "not run: an earlier point of its path, " + p.name(pt) + ", failed: " + before->reason;
      state = before->state;
      state_pending = !state;
      last = pt;
      continue;
    }
    if (p.stop()) return ran;
    if (state_pending) {
      state = p.load_state(last);
      state_pending = false;
    }
    const PointEnd end = p.run(pt, k == 0 ? nullptr : state);
    ++ran;
    if (end.kind == PointEnd::Kind::interrupted) return ran;
    if (end.kind == PointEnd::Kind::failed) ended = "not run: an earlier point of its path, " + p.name(pt) + ", failed: " + end.reason;
    state = end.state;
    last = pt;
  }
  return ran;
}

}  // namespace gds::sweep
