#pragma once
// The logic of one continuation path, independent of what a point is: the points run in path
// order, each from the final state of its predecessor; points already done are skipped (their
// final state is loaded only when a successor must run); the first failure ends the path, and
// every point after it gets a record saying why it did not run. The sweep drives DEM runs
// through it (sweep.cpp); the validation tests drive a Duffing oscillator through the same code
// (tests/sweeps/test_continuation.cpp).
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace gds::sweep {

// What a point's run left: its final state (opaque to the path logic) or why it failed.
struct PointEnd {
  enum class Kind { done, failed, interrupted } kind = Kind::done;
  std::shared_ptr<const void> state;  // Kind::done: the state its successor starts from
  std::string reason;                 // Kind::failed: status and reason, for the successors' records
};

class PathPoints {
 public:
  virtual ~PathPoints() = default;
  // The point's stored outcome if it is done already (done: its state may be left empty until
  // load_state is asked for it), else nothing.
  virtual std::optional<PointEnd> stored(std::size_t point) = 0;
  // The final state of a stored, successful point (read back from where it was stored).
  virtual std::shared_ptr<const void> load_state(std::size_t point) = 0;
  // Runs the point from `start` (nullptr: an independent start) and hands its outcome on.
  virtual PointEnd run(std::size_t point, const std::shared_ptr<const void>& start) = 0;
  // Records that the point was not run because the path ended before it.
  virtual void path_ended(std::size_t point, const std::string& reason) = 0;
  // Checked before each point: once true, the path stops (a rerun continues it).
  virtual bool stop() { return false; }
  // How a point is named in the reason of its successors' records.
  virtual std::string name(std::size_t point) { return std::to_string(point); }
};

// Runs a path (points in order). Returns the number of points run now.
std::size_t run_path(const std::vector<std::size_t>& points, PathPoints& p);

}  // namespace gds::sweep
