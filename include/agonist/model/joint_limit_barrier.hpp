// The path before 0.2: this header moved to agonist/arm/joint_limit_barrier.hpp, and this path goes in 0.3.
#pragma once
#pragma message("<agonist/model/joint_limit_barrier.hpp> moved to <agonist/arm/joint_limit_barrier.hpp>; the old path goes in agonist 0.3")
#include "agonist/arm/joint_limit_barrier.hpp"
