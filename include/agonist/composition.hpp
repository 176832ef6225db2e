// The path before 0.2: this header moved to agonist/projection.hpp, and this path goes in 0.3.
#pragma once
#pragma message("<agonist/composition.hpp> moved to <agonist/projection.hpp>; the old path goes in agonist 0.3")
#include "agonist/projection.hpp"
