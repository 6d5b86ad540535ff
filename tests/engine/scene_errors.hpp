#pragma once
// Scene text that must be refused with an InputError naming the key, the value and the rule.
#include <gtest/gtest.h>

#include <string>

#include "engine/common/input_error.hpp"
#include "engine/scene/scene_io.hpp"

namespace gds::test {

// Parsing `toml` throws an InputError on `key` (with `key_prefix`: on a key that starts with it)
// whose message contains `rule_part`.
inline void expect_scene_error(const std::string& toml, const std::string& key, const std::string& rule_part, bool key_prefix = false) {
  try {
    parse_scene_toml(toml);
    ADD_FAILURE() << "accepted: " << toml;
  } catch (const InputError& e) {
    EXPECT_EQ(key_prefix ? e.key().substr(0, key.size()) : e.key(), key) << e.what();
    EXPECT_NE(std::string(e.what()).find(rule_part), std::string::npos) << e.what();
  }
}

}  // namespace gds::test
