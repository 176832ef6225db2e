// The path before 0.2: this header moved to agonist/arm/cartesian_impedance.hpp, and this path goes in 0.3.
#pragma once
#pragma message("<agonist/model/cartesian_impedance.hpp> moved to <agonist/arm/cartesian_impedance.hpp>; the old path goes in agonist 0.3")
#include "agonist/arm/cartesian_impedance.hpp"
