// The path before 0.2: this header moved to agonist/arm/controller.hpp, and this path goes in 0.3.
#pragma once
#pragma message("<agonist/model/controller.hpp> moved to <agonist/arm/controller.hpp>; the old path goes in agonist 0.3")
#include "agonist/arm/controller.hpp"
