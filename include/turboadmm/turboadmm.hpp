#pragma once
// Umbrella header of the TurboADMM library.

#include "turboadmm/centralized/osqp_backend.hpp"
#include "turboadmm/centralized/proxqp_backend.hpp"
#include "turboadmm/centralized_qp.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/kkt.hpp"
#include "turboadmm/linearization.hpp"
#include "turboadmm/problem.hpp"
#include "turboadmm/qp_backend.hpp"
#include "turboadmm/qps.hpp"
#include "turboadmm/report.hpp"
#include "turboadmm/scenario.hpp"
#include "turboadmm/sqp.hpp"
#include "turboadmm/status.hpp"
#include "turboadmm/trajectory.hpp"
#include "turboadmm/version.hpp"
