// The path before 0.2: this header moved to agonist/arm/robot_model.hpp, and this path goes in 0.3.
#pragma once
#pragma message("<agonist/model/robot_model.hpp> moved to <agonist/arm/robot_model.hpp>; the old path goes in agonist 0.3")
#include "agonist/arm/robot_model.hpp"
