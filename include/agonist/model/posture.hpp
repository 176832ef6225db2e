// The path before 0.2: this header moved to agonist/planning/posture.hpp, and this path goes in 0.3.
#pragma once
#pragma message("<agonist/model/posture.hpp> moved to <agonist/planning/posture.hpp>; the old path goes in agonist 0.3")
#include "agonist/planning/posture.hpp"
