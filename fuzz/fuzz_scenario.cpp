// libFuzzer target: scenario files. Differential checks on every accepted file:
//  - it passes validate() (the reader may accept nothing invalid),
//  - it writes and reads back to an identical problem,
//  - small ones are solved (OSQP, a few SQP iterations); a "solved" result must pass the
//    independent checks of problem/trajectory.hpp, else abort().
// Malformed files must throw ParseError with a message that is valid UTF-8 (Python decodes
// it strictly); any other exception escapes and is a crash.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>

#include "turboadmm/turboadmm.hpp"

namespace {

using namespace turboadmm;

[[noreturn]] void defect(const char* what) {
  std::fprintf(stderr, "fuzz_scenario: %s\n", what);
  std::abort();
}

bool is_valid_utf8(const std::string& s) {
  for (std::size_t k = 0; k < s.size();) {
    const auto c = static_cast<unsigned char>(s[k]);
    std::size_t n = 0;
    if (c < 0x80) n = 1;
    else if (c >= 0xC2 && c < 0xE0) n = 2;
    else if (c >= 0xE0 && c < 0xF0) n = 3;
    else if (c >= 0xF0 && c < 0xF5) n = 4;
    if (n == 0 || k + n > s.size()) return false;
    for (std::size_t j = 1; j < n; ++j)
      if ((static_cast<unsigned char>(s[k + j]) & 0xC0) != 0x80) return false;
    k += n;
  }
  return true;
}

bool identical(const Matrix& a, const Matrix& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index k = 0; k < a.size(); ++k)
    if (!(a.data()[k] == b.data()[k])) return false;  // exact; -0 == 0 is fine for a problem
  return true;
}

bool identical(const Problem& a, const Problem& b) {
  if (a.horizon != b.horizon || a.d_safe != b.d_safe || !(a.pairs == b.pairs) || a.num_agents() != b.num_agents())
    return false;
  for (int k = 0; k < a.num_agents(); ++k) {
    const AgentModel &x = a.agents[k], &y = b.agents[k];
    if (x.name != y.name || x.radius != y.radius) return false;
    const Matrix* fx[] = {&x.A, &x.B, &x.C, &x.Q, &x.R, &x.Q_T, &x.reference};
    const Matrix* fy[] = {&y.A, &y.B, &y.C, &y.Q, &y.R, &y.Q_T, &y.reference};
    for (int f = 0; f < 7; ++f)
      if (!identical(*fx[f], *fy[f])) return false;
    const Vector* vx[] = {&x.x_min, &x.x_max, &x.u_min, &x.u_max, &x.x0};
    const Vector* vy[] = {&y.x_min, &y.x_max, &y.u_min, &y.u_max, &y.x0};
    for (int f = 0; f < 5; ++f)
      if (!identical(*vx[f], *vy[f])) return false;
  }
  return true;
}

bool is_small(const Problem& p) {
  if (p.num_agents() > 3 || p.horizon > 10) return false;
  for (const AgentModel& a : p.agents)
    if (a.state_dim() > 6 || a.input_dim() > 6) return false;
  return true;
}

// The tolerances of SqpSettings, applied here to whole-problem scales: looser than the
// solver's per-entry gate, and computed independently of it.
double largest_finite_bound(const Problem& p) {
  double b = 1.0;
  for (const AgentModel& a : p.agents)
    for (const Vector* v : {&a.x_min, &a.x_max, &a.u_min, &a.u_max})
      for (Eigen::Index k = 0; k < v->size(); ++k)
        if (std::isfinite((*v)(k))) b = std::max(b, std::abs((*v)(k)));
  return b;
}

double largest_dynamics_term(const Problem& p, const Trajectory& traj) {
  double s = 1.0;
  for (int i = 0; i < p.num_agents(); ++i)
    for (int t = 0; t < p.horizon; ++t)
      s = std::max({s, (p.agents[i].A * traj.states[i].col(t)).cwiseAbs().maxCoeff(),
                    (p.agents[i].B * traj.inputs[i].col(t)).cwiseAbs().maxCoeff(),
                    traj.states[i].col(t + 1).cwiseAbs().maxCoeff()});
  return s;
}

void check_solved(const Problem& p, const SqpResult& r, const SqpSettings& settings) {
  if (r.trajectory.empty()) defect("solved without a trajectory");
  if (min_separation(p, r.trajectory).distance < p.d_safe - 1e-6) defect("solved with a collision");
  if (!(bound_violation(p, r.trajectory) <= settings.bound_tolerance * largest_finite_bound(p)))
    defect("solved outside the boxes");
  if (!(dynamics_residual(p, r.trajectory) <= settings.dynamics_tolerance * largest_dynamics_term(p, r.trajectory)))
    defect("solved off the dynamics");
}

void solve_small(const Problem& p) {
  SqpSettings settings;
  settings.max_iterations = 4;
  try {
    SqpSolver solver(make_backend("osqp"), settings);
    solver.setup(p);
    const SqpResult r = solver.solve();
    if (is_solved(r.status)) check_solved(p, r, settings);
  } catch (const InvalidInputError&) {
    // setup may refuse what validate() accepts (the resource check): an answer, not a defect
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Problem problem;
  try {
    problem = read_scenario_json(text, "fuzz.json");
  } catch (const ParseError& e) {
    if (!is_valid_utf8(e.what())) defect("a ParseError message is not valid UTF-8");
    return 0;
  }
  try {
    validate(problem);
  } catch (const InvalidInputError&) {
    defect("the reader accepted a problem that validate() rejects");
  }
  const Problem again = read_scenario_json(write_scenario_json(problem, "fuzz"), "written.json");
  if (!identical(problem, again)) defect("write + read does not give the same problem");
  if (is_small(problem)) solve_small(problem);
  return 0;
}
