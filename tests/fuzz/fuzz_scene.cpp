// libFuzzer target: bytes -> scene, through the path `gdsweep scene FILE` / `gdsweep run FILE`
// take (parse_scene_toml: TOML parse, preset, every key, validate_scene). gds::InputError is the
// only expected failure. A scene that is accepted must also survive its own resolved form
// (scene_to_toml, what `gdsweep scene` prints, run files store and a resumed sweep re-reads as
// base_scene.toml): it must parse back, and resolve to the identical text.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "engine/common/input_error.hpp"
#include "engine/scene/scene_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  gds::Scene scene;
  try {
    scene = gds::parse_scene_toml(text, "fuzz.toml");
  } catch (const gds::InputError&) {
    return 0;  // bad input, reported with exit code 2 by the CLI: expected
  }
  // Any other exception escapes to libFuzzer and is reported as a crash (uncaught exception).
  const std::string resolved = gds::scene_to_toml(scene);
  std::string again;
  try {
    again = gds::scene_to_toml(gds::parse_scene_toml(resolved, "resolved.toml"));
  } catch (const gds::InputError& e) {
    std::fprintf(stderr, "accepted scene whose resolved form is refused: %s\n--- resolved ---\n%s\n", e.what(), resolved.c_str());
    std::abort();
  }
  if (again != resolved) {
    std::fprintf(stderr, "resolved scene does not round-trip\n--- first ---\n%s\n--- second ---\n%s\n", resolved.c_str(), again.c_str());
    std::abort();
  }
  return 0;
}
