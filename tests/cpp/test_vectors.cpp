// The C++ core against the shared test vectors written by tests/vectors/make_vectors.py from
// the plain-Python reference of SPEC 1-2; tests/test_vectors.py checks the bindings on the same
// file, so C++, Python and the reference agree.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agonist/fic.hpp"
#include "source_paths.hpp"

namespace {

using agonist::ConvergenceRule;
using agonist::FicAxis;
using agonist::FicOptions;
using agonist::RestPhase;
using agonist::Profile;
using agonist::ProfileKind;
using agonist::ProfileParameters;

std::vector<double> numbers(std::istringstream& line) {
  std::vector<double> values;
  std::string token;
  while (line >> token) values.push_back(std::strtod(token.c_str(), nullptr));
  return values;
}

bool close(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  // 1e-9: the hold-averaged force is a difference quotient of energies, which turns the last-digit
  // differences of the core (expm1) and the reference (1 - exp) into ~1e-11 relative ones of force.
  return std::abs(a - b) <= 1e-9 * (1.0 + std::abs(b));
}

TEST(SharedVectors, CoreMatchesReference) {
  std::ifstream file(agonist_test::vectors_dir() + "/fic_sequences.txt");
  ASSERT_TRUE(file.good()) << "missing " << agonist_test::vectors_dir() << "/fic_sequences.txt";
  std::string text, keyword, name;
  FicOptions options;
  FicAxis axis;
  int cases = 0, steps = 0;
  while (std::getline(file, text)) {
    std::istringstream line(text);
    line >> keyword;
    if (keyword == "case") {
      line >> name;
    } else if (keyword == "options") {
      std::string rule, rest_phase;
      double rest_band = 0.0;
      line >> rule >> rest_band >> rest_phase;
      const std::vector<double> v = numbers(line);
      options = FicOptions{};
      options.rule = rule == "original" ? ConvergenceRule::original : ConvergenceRule::antagonist;
      options.rest_band = rest_band;
      options.rest_phase = rest_phase == "unchanged" ? RestPhase::unchanged : RestPhase::diverging;
      options.damping = v[0];
      options.hold_period = v[1];
      options.delay_ticks = v[2];
    } else if (keyword == "profile") {
      std::string kind;
      line >> kind;
      const std::vector<double> v = numbers(line);
      const Profile profile =
          kind == "linear" ? Profile(ProfileParameters{ProfileKind::linear, v[0], 0, 0, 0, 20})
                           : Profile(ProfileParameters{ProfileKind::sigmoid, v[0], v[1], v[2], v[3], v[4]});
      axis = FicAxis(profile, options);
      ++cases;
    } else if (keyword == "step") {
      const std::vector<double> v = numbers(line);
      const double h = axis.update(v[0], v[1], v[2]);
      ASSERT_TRUE(close(h, v[3])) << name << " step " << steps << ": " << h << " vs " << v[3];
      ASSERT_EQ(axis.diverging(), v[4] != 0.0) << name << " step " << steps;
      ASSERT_TRUE(close(axis.peak_error(), v[5])) << name << " step " << steps;
      ASSERT_TRUE(close(axis.stored_energy(), v[6])) << name << " step " << steps;
      ++steps;
    }
  }
  EXPECT_GE(cases, 20);
  EXPECT_GE(steps, 20 * 200);
}

}  // namespace
