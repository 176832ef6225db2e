// The path before 0.2: this header moved to agonist/arm/compositions.hpp, and this path goes in 0.3.
#pragma once
#pragma message("<agonist/model/compositions.hpp> moved to <agonist/arm/compositions.hpp>; the old path goes in agonist 0.3")
#include "agonist/arm/compositions.hpp"
