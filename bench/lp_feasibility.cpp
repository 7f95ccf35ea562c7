#include "lp_feasibility.hpp"

#include <glpk.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace turboadmm::bench {

namespace {

// GLPK bound type of [lo, hi] with ±inf allowed.
int bound_type(double lo, double hi) {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) return lo == hi ? GLP_FX : GLP_DB;
  if (has_lo) return GLP_LO;
  if (has_hi) return GLP_UP;
  return GLP_FR;
}

const char* status_name(int s) {
  switch (s) {
    case GLP_OPT: return "GLP_OPT";
    case GLP_FEAS: return "GLP_FEAS";
    case GLP_INFEAS: return "GLP_INFEAS";
    case GLP_NOFEAS: return "GLP_NOFEAS";
    case GLP_UNBND: return "GLP_UNBND";
    default: return "GLP_UNDEF";
  }
}

}  // namespace

LpFeasibility check_feasibility(const SparseQP& qp) {
  glp_prob* lp = glp_create_prob();
  const int m = qp.num_rows(), n = qp.num_variables();
  glp_set_obj_dir(lp, GLP_MIN);  // zero objective: any feasible point is optimal
  glp_add_rows(lp, m);
  glp_add_cols(lp, n);
  for (int r = 0; r < m; ++r)
    glp_set_row_bnds(lp, r + 1, bound_type(qp.row_lower(r), qp.row_upper(r)), qp.row_lower(r), qp.row_upper(r));
  for (int c = 0; c < n; ++c)
    glp_set_col_bnds(lp, c + 1, bound_type(qp.var_lower(c), qp.var_upper(c)), qp.var_lower(c), qp.var_upper(c));
  std::vector<int> ia{0}, ja{0};  // GLPK arrays are 1-based
  std::vector<double> ar{0.0};
  for (int c = 0; c < qp.A.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(qp.A, c); it; ++it) {
      ia.push_back(static_cast<int>(it.row()) + 1);
      ja.push_back(c + 1);
      ar.push_back(it.value());
    }
  glp_load_matrix(lp, static_cast<int>(ar.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp parm;
  glp_init_smcp(&parm);
  parm.msg_lev = GLP_MSG_OFF;
  parm.presolve = GLP_ON;
  const int ret = glp_simplex(lp, &parm);
  LpFeasibility out;
  const int status = glp_get_prim_stat(lp);
  out.glpk_status = ret == GLP_ENOPFS ? "GLP_NOFEAS (found by the presolver)" : status_name(status);
  out.feasible = ret == 0 && status == GLP_FEAS;
  if (out.feasible) {  // recompute the violation of GLPK's point from the QP data
    Vector z(n);
    for (int c = 0; c < n; ++c) z[c] = glp_get_col_prim(lp, c + 1);
    const Vector Az = qp.A * z;
    for (int r = 0; r < m; ++r)
      out.max_violation = std::max({out.max_violation, qp.row_lower(r) - Az[r], Az[r] - qp.row_upper(r)});
    for (int c = 0; c < n; ++c)
      out.max_violation = std::max({out.max_violation, qp.var_lower(c) - z[c], z[c] - qp.var_upper(c)});
  }
  glp_delete_prob(lp);
  return out;
}

}  // namespace turboadmm::bench
