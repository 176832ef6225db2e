#include "source_paths.hpp"

namespace agonist_test {

std::string models_dir() { return AGONIST_MODELS_DIR; }
std::string vectors_dir() { return AGONIST_VECTORS_DIR; }

}  // namespace agonist_test
