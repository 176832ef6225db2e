// The path before 0.2: this header moved to agonist/arm/tasks.hpp, and this path goes in 0.3.
#pragma once
#pragma message("<agonist/model/tasks.hpp> moved to <agonist/arm/tasks.hpp>; the old path goes in agonist 0.3")
#include "agonist/arm/tasks.hpp"
