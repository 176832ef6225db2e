// The tail of the C++ tick at a real loop's pace. A 1 kHz loop is judged by its worst tick, so
// this runs Controller::torque as a robot's loop does: once per 1 ms period, woken by an
// absolute-time sleep, for N periods (1e6 by default: about 17 minutes). Each period ticks paper
// 000's superposition (end-effector 6-D FIC, elbow 3-D FIC) and the nullspace projection
// (W = M(q)), each behind an output stage, and for each tick a spin: fixed arithmetic calibrated
// to last as long as that tick's median, the machine's own jitter on work of that length, at the
// same pace and in the same run. The four take turns within a period (each is first after the
// wait in a quarter of the periods). Prints p50, p99, p99.9, p99.99 and the max of each [us],
// then one JSON line of each tick's percentiles over its own spin's.
//   bench_tail [--smoke | --ticks N] [--realtime] [--busy-wait] [--same-state] [--records FILE]
// --smoke runs 2000 periods (to show the bench still runs; its ratios mean nothing); --realtime
// locks the memory and asks for SCHED_FIFO, as a robot's loop would (reported when refused);
// --busy-wait waits for each period on the clock, not asleep; --same-state gives every tick
// the same q and dq (a fresh sample each period), so that a tail that remains is not the data's;
// --records FILE writes each period's four durations [ns] as CSV, to see whether a slow tick
// shares its period with a slow spin (the machine) or not (the tick's own).
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "agonist/agonist.hpp"
#include "agonist/arm/controller.hpp"
#include "timing.hpp"
#include "tree_fixture.hpp"

namespace {

using Clock = std::chrono::steady_clock;
constexpr long kPeriodNs = 1000000;  // 1 kHz
constexpr std::array<double, 5> kQuantiles{0.5, 0.99, 0.999, 0.9999, 1.0};
constexpr std::array<const char*, 5> kQuantileNames{"p50", "p99", "p99.9", "p99.99", "max"};

struct Options {
  long ticks = 1000000;
  bool realtime = false;
  bool busy_wait = false;  ///< wait for the next period spinning on the clock, not asleep
  bool same_state = false;  ///< every tick at q0, dq = 0
  std::string records;      ///< a CSV file of every period's durations, or empty
};

Options parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == "--smoke") {
      options.ticks = 2000;
    } else if (argument == "--realtime") {
      options.realtime = true;
    } else if (argument == "--busy-wait") {
      options.busy_wait = true;
    } else if (argument == "--same-state") {
      options.same_state = true;
    } else if (argument == "--records" && i + 1 < argc) {
      options.records = argv[++i];
    } else if (argument == "--ticks" && i + 1 < argc) {
      options.ticks = std::strtol(argv[++i], nullptr, 10);
    } else {
      std::fprintf(stderr,
                   "bench_tail: unknown argument '%s' (use --smoke, --ticks N, --realtime, --busy-wait, --same-state, --records FILE)\n",
                   argv[i]);
      std::exit(2);
    }
  }
  if (options.ticks < 100) {
    std::fprintf(stderr, "bench_tail: --ticks must be >= 100, got %ld\n", options.ticks);
    std::exit(2);
  }
  return options;
}

/// Fixed work of `iterations` dependent multiply-adds (the compiler cannot drop or shorten it).
double spin(long iterations, double seed) {
  double x = seed;
  for (long i = 0; i < iterations; ++i) x = x * 0.999999 + 1e-9;
  return x;
}

double elapsed_ns(Clock::time_point start) {
  return std::chrono::duration<double, std::nano>(Clock::now() - start).count();
}

/// The sample's value at quantile q (nearest rank), the max at q = 1.
std::array<double, 5> quantiles(std::vector<double> samples) {
  std::sort(samples.begin(), samples.end());
  std::array<double, 5> values{};
  for (std::size_t k = 0; k < kQuantiles.size(); ++k) {
    const auto rank = static_cast<std::size_t>(std::ceil(kQuantiles[k] * static_cast<double>(samples.size())));
    values[k] = samples[std::min(samples.size() - 1, rank == 0 ? 0 : rank - 1)];
  }
  return values;
}

/// Runs `bodies` once per 1 ms period for `periods` periods, each timed into its column of
/// `samples` [ns], after an untimed `prepare(k)`; they take turns in their order within a
/// period. The next period is waited for asleep (clock_nanosleep to an absolute time, as a
/// robot's loop waits) or, with `busy_wait`, spinning on the clock (which keeps the caches and
/// the core's clock warm).
void run_paced(const std::function<void(long)>& prepare, const std::vector<std::function<void(long)>>& bodies,
               long first, long periods, bool busy_wait, std::vector<std::vector<double>>& samples) {
  timespec wake{};
  clock_gettime(CLOCK_MONOTONIC, &wake);
  for (long k = 0; k < periods; ++k) {
    wake.tv_nsec += kPeriodNs;
    if (wake.tv_nsec >= 1000000000L) {
      wake.tv_nsec -= 1000000000L;
      ++wake.tv_sec;
    }
    if (busy_wait) {
      timespec now{};
      do clock_gettime(CLOCK_MONOTONIC, &now);
      while (now.tv_sec < wake.tv_sec || (now.tv_sec == wake.tv_sec && now.tv_nsec < wake.tv_nsec));
    } else {
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr);
    }
    prepare(first + k);
    for (std::size_t turn = 0; turn < bodies.size(); ++turn) {
      const std::size_t which = (turn + static_cast<std::size_t>(k)) % bodies.size();
      const auto start = Clock::now();
      bodies[which](first + k);
      samples[which][static_cast<std::size_t>(k)] = elapsed_ns(start);
    }
  }
}

/// Where body `which` ran in period k (0: first after the wait), as run_paced orders them.
std::size_t position(std::size_t which, std::size_t k, std::size_t bodies = 4) {
  return (which + bodies - k % bodies) % bodies;
}

/// Every period's durations [ns], one row per period: the two ticks, then their spins.
void write_records(const std::string& path, const std::vector<std::vector<double>>& samples) {
  std::FILE* file = std::fopen(path.c_str(), "w");
  if (file == nullptr) {
    std::fprintf(stderr, "bench_tail: cannot write --records %s\n", path.c_str());
    std::exit(2);
  }
  std::fprintf(file, "superposition_ns,projection_ns,superposition_spin_ns,projection_spin_ns\n");
  for (std::size_t k = 0; k < samples[0].size(); ++k)
    std::fprintf(file, "%.0f,%.0f,%.0f,%.0f\n", samples[0][k], samples[1][k], samples[2][k], samples[3][k]);
  std::fclose(file);
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  if (options.realtime) {
    const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    sched_param priority{};
    priority.sched_priority = 80;
    const bool fifo = sched_setscheduler(0, SCHED_FIFO, &priority) == 0;
    std::printf("realtime: memory locked %s, SCHED_FIFO 80 %s\n", locked ? "yes" : "refused",
                fifo ? "yes" : "refused");
  }

  agonist::testing::TreeFixture tree;
  agonist::OutputStageOptions stage;
  stage.period = 1e-3;
  stage.torque_limits = tree.torque_limits;
  using agonist::NodePtr;
  agonist::Controller superposition(
      tree.model, std::make_shared<agonist::Superposition>(std::vector<NodePtr>{tree.ee, tree.elbow}), stage);
  agonist::Controller projection(
      tree.model,
      std::make_shared<agonist::NullspaceProjection>(std::vector<agonist::TaskPtr>{tree.ee},
                                                     std::vector<NodePtr>{tree.elbow}, agonist::Weighting::mass),
      stage);

  // The arm moves along a slow sinusoid about q0, so that every tick sees a new, smooth state
  // (or, with --same-state, stays at q0).
  agonist::RobotState state;
  state.q = tree.q0;
  state.dq = Eigen::VectorXd::Zero(tree.model->nv());
  const double amplitude = options.same_state ? 0.0 : 1.0;
  const std::function<void(long)> advance = [&](long k) {
    const double t = 1e-3 * static_cast<double>(k);
    state.q = tree.q0 + amplitude * 0.05 * std::sin(2.0 * t) * Eigen::VectorXd::Ones(tree.model->nv());
    state.dq = amplitude * 0.1 * std::cos(2.0 * t) * Eigen::VectorXd::Ones(tree.model->nv());
    state.sequence = static_cast<std::uint64_t>(k + 1);
  };
  double sink = 0.0;

  // Calibration at the same pace, with both ticks taking turns as they will: each tick's p50, and
  // the spin that lasts as long. A first pass of the same length warms up (the output stage's
  // soft start, the core's clock): the first periods ran slower than the rest.
  const std::function<void(long)> superposition_tick = [&](long) { sink += superposition.torque(state)[0]; };
  const std::function<void(long)> projection_tick = [&](long) { sink += projection.torque(state)[0]; };
  const long calibration = std::min(options.ticks, 5000L);
  std::vector<std::vector<double>> samples(4, std::vector<double>(static_cast<std::size_t>(options.ticks), 0.0));
  std::vector<std::vector<double>> warm(2, std::vector<double>(static_cast<std::size_t>(calibration), 0.0));
  for (long pass = 0; pass < 2; ++pass)
    run_paced(advance, {superposition_tick, projection_tick}, pass * calibration, calibration, options.busy_wait, warm);
  const long probe = 1000;
  const double per_iteration = agonist::bench::time_per_call([&](int i) { sink += spin(probe, i); }, 2000) /
                               static_cast<double>(probe);
  std::array<double, 2> medians{};
  std::array<long, 2> iterations{};
  for (std::size_t which = 0; which < 2; ++which) {
    medians[which] = quantiles(warm[which])[0];
    iterations[which] = std::max(1L, std::lround(medians[which] / per_iteration));
  }

  // The measured periods, the controllers carrying on from the calibration's state.
  const auto spin_of = [&](std::size_t which) -> std::function<void(long)> {
    return [&, which](long k) { sink += spin(iterations[which], static_cast<double>(k)); };
  };
  run_paced(advance, {superposition_tick, projection_tick, spin_of(0), spin_of(1)}, 2 * calibration, options.ticks,
            options.busy_wait, samples);

  std::printf("agonist C++ tick tail: %ld periods at 1 kHz (waiting %s%s), each tick beside a spin calibrated to "
              "its p50 at that pace (%.2f us: %ld iterations; %.2f us: %ld)\n",
              options.ticks, options.busy_wait ? "on the clock" : "asleep", options.same_state ? ", one state" : "",
              medians[0] / 1e3, iterations[0], medians[1] / 1e3, iterations[1]);
  std::printf("%-44s", "[us]");
  for (const char* name : kQuantileNames) std::printf(" %9s", name);
  std::printf("\n");
  if (!options.records.empty()) write_records(options.records, samples);
  const std::array<const char*, 4> names{"tick: Superposition(ee, elbow) + output stage",
                                         "tick: NullspaceProjection, W = M(q) + stage",
                                         "spin of the superposition's p50", "spin of the projection's p50"};
  std::array<std::array<double, 5>, 4> table{};
  for (std::size_t which = 0; which < 4; ++which) {
    table[which] = quantiles(samples[which]);
    std::printf("%-44s", names[which]);
    for (double value : table[which]) std::printf(" %9.2f", value / 1e3);
    std::printf("\n");
  }
  // The two ticks share the arm's model and tasks. Where one ran earlier in the same period, the
  // other finds that memory in the cache; where it is the first tick after the wait, it may not.
  std::printf("split by whether the other tick ran earlier in the same period (their shared model data in the cache):\n");
  const std::array<const char*, 2> ticks{"superposition", "projection"};
  std::array<std::array<double, 5>, 2> warm_table{};
  for (std::size_t which = 0; which < 2; ++which) {
    std::array<std::vector<double>, 2> split;  // [0]: the other tick ran before it, [1]: it did not
    for (std::size_t k = 0; k < samples[which].size(); ++k)
      split[position(1 - which, k) < position(which, k) ? 0 : 1].push_back(samples[which][k]);
    for (std::size_t part = 0; part < 2; ++part) {
      const auto values = quantiles(split[part]);
      if (part == 0) warm_table[which] = values;
      std::printf("%-44s", (std::string(ticks[which]) + (part == 0 ? ", after the other tick" : ", before it")).c_str());
      for (double value : values) std::printf(" %9.2f", value / 1e3);
      std::printf("\n");
    }
  }
  std::vector<std::pair<std::string, double>> ratios;
  for (std::size_t k = 0; k < kQuantiles.size(); ++k) {
    ratios.emplace_back(std::string("superposition ") + kQuantileNames[k] + " / its spin", table[0][k] / table[2][k]);
    ratios.emplace_back(std::string("projection ") + kQuantileNames[k] + " / its spin", table[1][k] / table[3][k]);
  }
  for (std::size_t which = 0; which < 2; ++which)
    ratios.emplace_back(std::string(ticks[which]) + " after the other tick p99.99 / its spin",
                        warm_table[which][3] / table[2 + which][3]);
  agonist::bench::print_ratios_json(ratios);
  return sink == 12345.678 ? 1 : 0;
}
