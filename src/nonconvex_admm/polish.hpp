#pragma once
// Active-set polish of the convexified QP (internal; docs/design.md §2.4). Near its end, ADMM
// knows which constraints act long before its residuals reach tolerance: the agents' boxes it
// holds at equality and the pair rows whose copies its projection keeps on the boundary. With
// those guessed, the QP
//
//   minimize Σ_i ½ u_iᵀ H_i u_i + g_iᵀ u_i   (condensed: x_i = φ_i + Γ_i u_i; ρ plays no part)
//   subject to  the guessed boxes at equality, n_rᵀ(p_i,t − p_j,t) = d on the guessed pair rows r,
//
// is one linear system: per agent, the projected inverse Z_i = H_i⁻¹ − X_i S_i⁻¹ X_iᵀ
// (X = H⁻¹A_wᵀ, S = A_w X) gives the agent's position on each of its rows as an affine function
// of the row multipliers, and the rows' multipliers λ solve the small Schur system
// K λ = b, K = Σ_i E_i Z_i E_iᵀ (E_i: the rows' normals times the position map C Γ_i). The
// answer is accepted only when it is a KKT point of the whole convexified QP: every box and
// every pair row of the consensus satisfied, every multiplier of the right sign (λ ≤ μ for
// elastic rows, whose slacks are then zero). A convex QP's KKT point is its optimum, so a
// polish can only end a solve earlier, never change what it solves.

#include <Eigen/Cholesky>
#include <vector>

#include "turboadmm/convexification/linearization.hpp"
#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm::detail {

// A pair row (pair e, step t = 1..T) of the convexified QP.
struct PairRow {
  int pair = 0;
  int step = 0;
  friend bool operator==(const PairRow& a, const PairRow& b) { return a.pair == b.pair && a.step == b.step; }
};

// The factorization of the rows' dual matrix K (+ ridge), all rows: the dual's steps solve for
// their free rows through it (a Schur complement on the bound ones).
struct PolishFactor {
  Eigen::LLT<Matrix> llt;
  Eigen::Index size = 0;  // K's rows (0: none yet)
  bool fresh = false;     // of the K being solved (else of an earlier one: refinement checked)
  Matrix inverse_columns;               // (K + ridge)⁻¹ e_r, computed when row r is first bound
  std::vector<unsigned char> have_column;
};

// What one polish hands the next (the re-linearized QP's), to start where it ended: the rows'
// dual state and the factorization, reused (with refinement against the new K) while the rows
// are the same.
struct PolishWarmStart {
  std::vector<signed char> dual_state;  // per active row: 0 free, −1 at λ = 0, +1 at λ = μ
  PolishFactor factor;
};

// λ = argmin ½λᵀKλ − bᵀλ over 0 ≤ λ ≤ μ (μ = +inf: λ ≥ 0), K symmetric positive semidefinite:
// the pair rows' multipliers of a polish. Starts from warm.dual_state (rows beyond it free) and
// warm.factor (refined against K if it is of an earlier K of the same size); leaves both where it
// ended. False when the steps do not settle or a factorization fails.
bool rows_dual(const Matrix& K, const Vector& b, double mu, Vector& lambda, PolishWarmStart& warm);

struct PolishResult {
  bool accepted = false;
  Trajectory trajectory;           // the QP's solution (accepted only)
  std::vector<Vector> multipliers;  // per pair, one per step (T): λ ≥ 0 of its rows, 0 off the guess
  const char* reason = "";          // why not accepted
};

class ActiveSetPolish {
 public:
  // The condensed original QP of every agent (state weights Q, Q_T, input weight R: no ADMM term).
  explicit ActiveSetPolish(const Problem& problem);

  // Solves the QP of `lin` with pair rows nᵀ(p_i − p_j) ≥ d_e + `margin` (d_e the pair's
  // distance) on `rows` (every row of the
  // consensus), the agents' working sets guessed from `guess` (the boxes it holds at equality)
  // and the pair rows `active` (a subset of `rows`) at equality. Rows found violated join
  // `active`; `warm` starts the rows' dual where the last solve left it and returns where this
  // one did.
  PolishResult solve(const Linearization& lin, double margin, const std::vector<PairRow>& rows,
                     std::vector<PairRow>& active, const Trajectory& guess, PolishWarmStart& warm) const;

 private:
  struct CondensedAgent {
    Matrix Hinv;      // H⁻¹, mT × mT
    Vector g;         // gradient, mT
    Matrix Gamma;     // x_1..x_T = φ + Γ u, nT × mT
    Vector phi;       // nT
    Matrix Chat;      // positions C x_t = p_free + Ĉ u, dT × mT
    Vector p_free;    // dT
  };
  // One active-set round for the agents' keys (per agent: −1 / +1 at the lower / upper bound of
  // each input entry, then of each state row; 0 free) and the held pair rows, which it updates
  // (reason kChanged) unless the answer is accepted.
  PolishResult attempt(const Linearization& lin, double margin, const std::vector<PairRow>& rows,
                       std::vector<PairRow>& active, std::vector<std::vector<signed char>>& keys,
                       PolishWarmStart& warm) const;
  const Problem* problem_;
  std::vector<CondensedAgent> agents_;
};

}  // namespace turboadmm::detail
