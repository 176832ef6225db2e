// What the C++ benchmarks share: the time per call of a body, the median of rounds, and the one
// JSON line of ratios every benchmark of the project ends with.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace agonist::bench {

/// Nanoseconds per call of `body(i)`, for i in [0, calls).
inline double time_per_call(const std::function<void(int)>& body, int calls) {
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < calls; ++i) body(i);
  const auto stop = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(stop - start).count() / calls;
}

inline double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

/// {"ratios": {name: ratio, ...}} with 3 decimals, on one line.
inline void print_ratios_json(const std::vector<std::pair<std::string, double>>& ratios) {
  std::printf("{\"ratios\": {");
  for (std::size_t i = 0; i < ratios.size(); ++i)
    std::printf("%s\"%s\": %.3f", i == 0 ? "" : ", ", ratios[i].first.c_str(), ratios[i].second);
  std::printf("}}\n");
}

}  // namespace agonist::bench
