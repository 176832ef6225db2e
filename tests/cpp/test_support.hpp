// Helpers shared by the GoogleTest files.
#pragma once

#include <functional>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "agonist/errors.hpp"

namespace agonist_test {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Expects `make` to throw agonist::ConfigError whose message contains `text`.
inline void expect_config_error(const std::function<void()>& make, const std::string& text) {
  try {
    make();
    ADD_FAILURE() << "no ConfigError for " << text;
  } catch (const agonist::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find(text), std::string::npos) << error.what();
  }
}

}  // namespace agonist_test
