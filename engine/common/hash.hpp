#pragma once
// The one hash of the code: 64-bit FNV-1a. Run ids, scene and settle keys, plan base hashes and
// the store digest are all FNV-1a of some bytes, so a changed constant here would change every
// id on disk.
#include <cstddef>
#include <cstdint>
#include <string>

namespace gds {

inline constexpr std::uint64_t kFnv1aOffset = 0xcbf29ce484222325ULL;

// A running FNV-1a over a byte stream (the store digest feeds it piece by piece).
struct Fnv1a {
  std::uint64_t h = kFnv1aOffset;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) { h ^= c[i]; h *= 0x100000001b3ULL; }
  }
  // A string with its length first, so that ("ab", "c") and ("a", "bc") differ.
  void text(const std::string& s) { const std::uint64_t n = s.size(); bytes(&n, sizeof n); bytes(s.data(), s.size()); }
};

// FNV-1a of a text's bytes alone (no length): ids and keys.
inline std::uint64_t fnv1a(const std::string& text, std::uint64_t h = kFnv1aOffset) {
  Fnv1a f{h};
  f.bytes(text.data(), text.size());
  return f.h;
}

}  // namespace gds
