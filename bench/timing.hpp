// What the C++ benchmarks share: the time per call of a body, the median of rounds, and the one
// JSON line of ratios every benchmark of the project ends with.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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

/// True for `--smoke` (a few iterations: the benchmark still runs, its ratios mean nothing),
/// false without arguments; any other argument exits with a message.
inline bool smoke_run(int argc, char** argv, const char* name) {
  if (argc == 1) return false;
  if (argc == 2 && std::strcmp(argv[1], "--smoke") == 0) return true;
  std::fprintf(stderr, "%s: the only argument is --smoke, got '%s'\n", name, argv[1]);
  std::exit(2);
}

/// {"ratios": {name: ratio, ...}} with 3 decimals, on one line.
inline void print_ratios_json(const std::vector<std::pair<std::string, double>>& ratios) {
  std::printf("{\"ratios\": {");
  for (std::size_t i = 0; i < ratios.size(); ++i)
    std::printf("%s\"%s\": %.3f", i == 0 ? "" : ", ", ratios[i].first.c_str(), ratios[i].second);
  std::printf("}}\n");
}

}  // namespace agonist::bench
