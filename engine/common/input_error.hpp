#pragma once
// Bad input is reported as one InputError naming the key, the offending value and the rule it
// breaks; the CLI turns it into a message and exit code 2 (before anything is written).
#include <stdexcept>
#include <string>

#include "engine/common/exit_codes.hpp"

namespace gds {


class InputError : public std::runtime_error {
 public:
  InputError(std::string key, std::string value, std::string rule)
      : std::runtime_error(key + " = " + value + ": " + rule),
        key_(std::move(key)), value_(std::move(value)), rule_(std::move(rule)) {}
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }
  const std::string& rule() const { return rule_; }

 private:
  std::string key_, value_, rule_;
};

}  // namespace gds
