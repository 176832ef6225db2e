// Where the C++ tests find the repository's files. The folders are compiled into one small object
// (source_paths.cpp), not into every test, so that a compiler cache shares the tests between
// clones in different folders.
#pragma once

#include <string>

namespace agonist_test {

/// The packaged MJCF models (src/agonist/arm/models), an absolute path.
std::string models_dir();
/// The shared test vectors (tests/vectors), an absolute path.
std::string vectors_dir();

}  // namespace agonist_test
