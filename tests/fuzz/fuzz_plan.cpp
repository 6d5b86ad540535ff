// libFuzzer target: bytes -> sweep plan, through the path `gdsweep sweep PLAN` takes
// (parse_plan: TOML parse, base scene and [set], axes, the grid expansion, points, and the
// validation of every run). gds::InputError is the only expected failure. A run whose scene breaks
// a rule is not an error (it is recorded as invalid); every accepted run must have an id, a finite
// cost, and a resolved scene that parses back to the same id (on a continuation path: the id of
// its scene and its predecessor, which must be the path's run before it).
#include <toml++/toml.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "engine/common/input_error.hpp"
#include "engine/scene/scene_io.hpp"
#include "sweeps/plan.hpp"

namespace {

// Relative scene files in a plan (geometry = ["quick-flat.toml"]) resolve against the example
// folder, as they would against the plan's own folder.
constexpr const char* kBaseDir = GDSWEEP_FUZZ_BASE_DIR;

// Grid + points beyond this are refused by parse_plan with an InputError, like a plan over
// sweep::kMaxPlanRuns: the same code path, small enough that one input stays fast.
constexpr std::size_t kMaxRuns = 128;  // the largest packaged example (paper-hysteresis) makes 120

// A scene path is the user's choice and is read as given (`base = "/dev/stdin"` would block,
// `/dev/zero` would fill memory): inputs whose strings name a path outside the example folder are
// skipped. The strings are checked after TOML decoding, so escapes cannot hide a '/'.
bool names_a_path(const toml::node& n) {
  if (const auto* s = n.as_string()) return s->get().find('/') != std::string::npos;
  if (const auto* a = n.as_array()) {
    for (const auto& e : *a)
      if (names_a_path(e)) return true;
  } else if (const auto* t = n.as_table()) {
    for (const auto& [k, v] : *t)
      if (names_a_path(v)) return true;
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    if (names_a_path(toml::parse(text, std::string_view("fuzz.toml")))) return 0;
  } catch (const toml::parse_error&) {
    // malformed TOML: parse_plan reports it as an InputError below
  }
  gds::sweep::Plan plan;
  try {
    plan = gds::sweep::parse_plan(text, "fuzz.toml", kBaseDir, kMaxRuns);
  } catch (const gds::InputError&) {
    return 0;  // bad plan, reported with exit code 2 by the CLI: expected
  }
  // Any other exception escapes to libFuzzer and is reported as a crash (uncaught exception).
  if (plan.runs.empty() || plan.runs.size() > kMaxRuns) {
    std::fprintf(stderr, "accepted plan with %zu runs (limit %zu)\n", plan.runs.size(), kMaxRuns);
    std::abort();
  }
  for (const auto& r : plan.runs) {
    // a point on a continuation path is identified by its scene and its predecessor's id
    const bool on_path = r.path >= 0;
    if (on_path && (r.predecessor >= 0) != !r.predecessor_id.empty()) {
      std::fprintf(stderr, "run %s: predecessor index %lld and id \"%s\" disagree\n", r.id.c_str(), r.predecessor, r.predecessor_id.c_str());
      std::abort();
    }
    if (on_path && r.predecessor >= 0 &&
        (static_cast<std::size_t>(r.predecessor) >= plan.runs.size() || plan.runs[static_cast<std::size_t>(r.predecessor)].id != r.predecessor_id)) {
      std::fprintf(stderr, "run %s: predecessor %lld is not run %s\n", r.id.c_str(), r.predecessor, r.predecessor_id.c_str());
      std::abort();
    }
    const std::string expected_id = on_path ? gds::sweep::continued_run_id(r.scene, r.predecessor_id) : gds::sweep::run_id(r.scene);
    if (r.id != expected_id || !std::isfinite(r.cost)) {
      std::fprintf(stderr, "run %s: id or cost (%g) inconsistent\n", r.id.c_str(), r.cost);
      std::abort();
    }
    if (!r.valid) continue;
    try {
      const gds::Scene back = gds::parse_scene_toml(gds::scene_to_toml(r.scene), "resolved.toml");
      if ((on_path ? gds::sweep::continued_run_id(back, r.predecessor_id) : gds::sweep::run_id(back)) != r.id) {
        std::fprintf(stderr, "run %s: resolved scene does not round-trip\n%s\n", r.id.c_str(), gds::scene_to_toml(r.scene).c_str());
        std::abort();
      }
    } catch (const gds::InputError& e) {
      std::fprintf(stderr, "run %s: valid run whose resolved scene is refused: %s\n%s\n", r.id.c_str(), e.what(), gds::scene_to_toml(r.scene).c_str());
      std::abort();
    }
  }
  return 0;
}
