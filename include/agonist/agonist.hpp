// agonist: passive, composable impedance control. Include this one header for the whole core.
#pragma once

#include "agonist/projection.hpp"
#include "agonist/damped_projection.hpp"
#include "agonist/errors.hpp"
#include "agonist/admittance.hpp"
#include "agonist/fic.hpp"
#include "agonist/haptic.hpp"
#include "agonist/impedance.hpp"
#include "agonist/output_stage.hpp"
#include "agonist/pose.hpp"
#include "agonist/profile.hpp"
#include "agonist/sampled_data.hpp"
#include "agonist/validation.hpp"
#include "agonist/version.hpp"
