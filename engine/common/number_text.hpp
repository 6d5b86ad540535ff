#pragma once
// Numbers as text, for messages, tables and ids. Each function's output is fixed: run ids,
// hashes and stored tables depend on it, so a change here changes results on disk.
// (scene_to_toml writes doubles with its own format_double: the scene text that run ids hash.)
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>

namespace gds {

/// The shortest text that reads back as the same double (std::to_chars): "0.1", "1e-05", "-nan".
inline std::string shortest_text(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// shortest_text, with every NaN written "nan" (a missing value, whatever its sign) for the
/// stored tables: manifests, CSV maps.
inline std::string table_text(double v) { return v != v ? "nan" : shortest_text(v); }

/// `v` with `significant` significant digits, as an ostream writes it: "0.0001235", "1.235e+06".
inline std::string significant_text(double v, int significant = 4) {
  std::ostringstream os;
  os.precision(significant);
  os << v;
  return os.str();
}

/// printf's text of one double under `format` (e.g. "%.3g").
inline std::string printf_text(const char* format, double v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

/// 16 lowercase hex digits: run ids, scene hashes, settle keys.
inline std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace gds
