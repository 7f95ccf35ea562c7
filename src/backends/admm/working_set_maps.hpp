#pragma once
// Explicit solution maps of the condensed agent QP, one per working set (internal; docs/design.md §4.3):
//
//   minimize ½ uᵀ H u + g(s)ᵀ u   subject to  lb ≤ u ≤ ub,  lbA ≤ Γ u ≤ ubA,   g(s) = g_c + G s
//
// where the gradient is affine in a parameter s (the agent's consensus sum in ADMM). With the
// working set W (active bounds and rows, as equalities Aw u = bw) fixed, the KKT system is
// linear, so the solution and the active constraints' multipliers are affine in s:
//
//   λ(s) = S⁻¹ (bw + Xᵀ g(s)),  u(s) = X λ(s) − H⁻¹ g(s),  X = H⁻¹ Awᵀ, S = Aw X,
//
// A map keeps the working set's factored system (X and the Cholesky factor of S, nV × nw and
// nw × nw) and evaluates it at s with one product H⁻¹G s (nV × dim s, cached) and a solve with
// S: the cost of an explicit affine map [u; λ] = f + F s, without building F (O(nV·nw·dim s)).
// A map anchored at a parameter s0 (its solution there (u0, λ0) kept) evaluates the change from
// s0 instead, whose rounding scales with |s − s0| rather than |s|. A map's answer is the QP's exact optimum when it
// is primal feasible and its multipliers have the right signs (the QP is strictly convex, so a
// KKT point is the optimum), whatever working set qpOASES holds. The maps of the last few
// working sets are kept, newest first: ADMM's iterates move between a handful of them.

#include <Eigen/Core>
#include <vector>

#include "backends/admm/updatable_cholesky.hpp"
#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

// Per bound (u) then per row (Γu): −1 at the lower bound, +1 at the upper, 0 inactive
// (qpOASES's getWorkingSetBounds / getWorkingSetConstraints convention).
using WorkingSetKey = std::vector<signed char>;

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The constant parts of the condensed QP that the maps are built from (owned by the AgentQp).
struct CondensedQpView {
  const Matrix* Hinv = nullptr;           // H⁻¹, nV × nV
  const Matrix* HinvG = nullptr;          // H⁻¹G, nV × dim s (the gradient's model g(s) = g_c + G s)
  const Vector* Hinv_gc = nullptr;        // H⁻¹g_c
  // The rows, nC × nV: Γ (n·T rows, row r belongs to x_{r/n + 1}), then any general rows
  // (obstacle rows, AgentQp::set_obstacle_rows) below it.
  const RowMajorMatrix* Gamma = nullptr;
  const Vector *lb = nullptr, *ub = nullptr, *lbA = nullptr, *ubA = nullptr;  // qpOASES bounds
  int state_dim = 0, input_dim = 0;  // n, m: u is m·T long
  // The general rows after Γ's n·T: row n·T + k is zero past its first extra_lengths[k] columns.
  const std::vector<int>* extra_lengths = nullptr;
  int box_rows() const { return static_cast<int>(Gamma->rows()) - extra_rows(); }
  int extra_rows() const { return extra_lengths == nullptr ? 0 : static_cast<int>(extra_lengths->size()); }
};

// What the maps check an answer against: the agent's own dynamics and boxes, in states and
// inputs (rolled out from u, not read from Γu: the engine needs the states anyway); the
// general rows after Γ (CondensedQpView::extra_lengths) are checked on u.
struct AgentBoxes {
  const AgentModel* agent = nullptr;
  int horizon = 0;
};

// A maximal independent subset, in order, of constraints whose Gram matrix (in the metric that
// matters: H⁻¹ for a working set) is S: an incremental Cholesky of S that skips each constraint
// whose pivot is below relative_pivot × its diagonal. A dependent equality that the kept ones
// satisfy is implied by them. `chol` is scratch (no allocation once it has held the largest S);
// the kept indices go into `kept`.
void independent_subset(const Matrix& S, double relative_pivot, Matrix& chol, std::vector<int>& kept);

class WorkingSetMaps {
 public:
  explicit WorkingSetMaps(int capacity = 8) : capacity_(capacity) {}

  int capacity() const { return capacity_; }
  int size() const { return static_cast<int>(maps_.size()); }
  bool empty() const { return maps_.empty(); }

  // A new Hessian or gradient model: forget every map.
  void reset(const CondensedQpView& qp);
  // The QP's bounds (lb, ub, lbA, ubA of the view) changed, its Hessian and constraint matrix
  // not (a new x0 moves the state boxes on Γu; the gradient's g_c is the owner's): every map
  // keeps its factored system and takes its constraints' new values; anchors are dropped.
  void follow_bounds();
  // A parameter s0 to anchor the map at (where qpOASES just solved): the map is then evaluated
  // as v(s0) + F (s − s0), whose rounding scales with |s − s0| instead of |s| (large gradients
  // at a high elastic weight). v(s0) is the working set's own KKT solution at s0, not qpOASES's
  // answer: qpOASES's (regularized, or started from a guessed working set) can be off by 1e-8
  // relative, and every later answer of the map would carry that error.
  struct Anchor {
    const Vector* s0 = nullptr;
  };
  // Adds the map of `key` in front (moves it there if present, re-anchored if an anchor is
  // given); drops the oldest beyond the capacity. False (nothing added) when the working set's
  // constraints are linearly dependent.
  bool insert(const WorkingSetKey& key, const Anchor& anchor);
  bool contains(const WorkingSetKey& key) const;
  long built() const { return built_; }  // maps built so far (insert() of a new working set)

  // The multiplier (≥ 0 at a lower bound, ≤ 0 at an upper one; 0 when inactive) of row r of the
  // last answer (solve or predict that returned a key), as qpOASES's getDualSolution gives it.
  double answer_row_multiplier(int r) const;

  // The first map, newest first, whose answer at s is the optimum: writes u, the states
  // (n × (T+1), column 0 = x0) and inputs (m × T), moves the map to the front and returns its
  // key. nullptr when none is (the outputs are then unchanged).
  const WorkingSetKey* solve(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes, Vector& u, Matrix& states,
                             Matrix& inputs);
  // When no map answers: up to `steps` primal-dual active-set steps from the newest map's
  // answer at s (Hintermüller, Ito & Kunisch 2002): constraints violated there join the working
  // set, active ones with wrongly signed multipliers leave it, and the new working set's
  // solution at s alone is computed and tried: the working set's factor of S is updated one
  // constraint at a time (UpdatableCholesky, O(nw²) each) and its solution read from the cached
  // columns H⁻¹a (O(nV·nw)), no X built. Only the working set that
  // answers gets a map, anchored at s. Same certificate as solve() (an answer is the exact
  // optimum), so a step can only save a qpOASES call, never change a result; nullptr when none
  // answered.
  // With `dual`, then Goldfarb & Idnani's dual active-set method (AgentQpOptions::dual_active_set).
  const WorkingSetKey* predict(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes, int steps, bool dual,
                               Vector& u, Matrix& states, Matrix& inputs);

 private:
  struct Constraints {
    std::vector<int> active;  // the active constraints' indices in [bounds; rows], in factor order
    std::vector<int> sign;    // per active constraint: +1 needs λ ≥ 0, −1 needs λ ≤ 0, 0 equality
  };
  // A working set's KKT system: X = H⁻¹Awᵀ, the lower Cholesky factor L of S = Aw X, bw.
  struct System : Constraints {
    Matrix X, L;
    Vector bw;
  };
  struct Map : System {
    WorkingSetKey key;
    bool anchored = false;
    Vector s0, u0, lam0;  // a known solution: evaluated as the change from it
  };
  // The working set of the active-set steps (work_, its bw in work_bw_), factored in factor_
  // and changed one constraint at a time.
  const double* column(int id);                // H⁻¹ a_id (a row's is computed at its first use)
  double gram(int a, int b) const;             // a_aᵀ H⁻¹ a_b, both columns ready
  void fill_gram_column(int id);               // gram_column_: a_idᵀH⁻¹ against work_'s, then its own
  double constraint_dot(int id, const Vector& v) const;        // a_idᵀ v (a bound's entry or Γ_r v)
  double constraint_bound(int id, signed char side) const;     // its lower (side −1) or upper bound
  void push_active(int id, signed char side);  // id into work_ (sign, bw) once the factor took it
  bool join(int id, signed char side);          // false (nothing changes) when id depends on the others
  void leave(int k);                            // drops work_'s k-th constraint
  void load(const Map& map);                    // work_ := the map's working set
  bool load(const WorkingSetKey& key);          // false when its constraints are dependent
  void work_value();                            // v_ = [u; λ] of work_ at qs_ (H⁻¹ g(s))
  // A new map, in front, of work_ (its key `key`); drops the oldest beyond the capacity.
  // Anchored at s with v_ as the solution there when s is given.
  void insert_work(const WorkingSetKey& key, const Eigen::Ref<const Vector>* s);
  // predict()'s last resort: Goldfarb & Idnani's dual active-set method from the newest map's
  // working set (less its wrongly signed constraints), up to `iterations` changes.
  const WorkingSetKey* dual_active_set(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes, int iterations,
                                       Vector& u, Matrix& states, Matrix& inputs);
  void make_dual_feasible();  // drops work_'s most wrongly signed constraint until none is (v_ follows)
  // The most violated constraint outside work_ at u_ (states x_): its index, or −1; `side` −1
  // (below its lower bound) or +1.
  int most_violated(const AgentBoxes& boxes, signed char& side) const;
  // The dual method's changes until constraint p (side ±1) holds: false when the QP is
  // infeasible along it, p depends on work_, or max_changes ran out (work_ is then unusable).
  bool dual_step(int p, signed char side, int& changes, int max_changes);
  // predict()'s steps from current_key_ (work_), whose solution at s is v_ and x_ (whole rollout).
  const WorkingSetKey* active_set_steps(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes, int steps,
                                        Vector& u, Matrix& states, Matrix& inputs);
  void anchor_map(Map& map, const Anchor& anchor);  // v(s0) by the map's own system
  // v_ = [u; λ] of system w at s, as the change from `anchor` when given.
  void value(const System& w, const Eigen::Ref<const Vector>& s, const Map* anchor);
  void map_value(const Map& map, const Eigen::Ref<const Vector>& s);  // v_
  bool roll_out(const AgentBoxes& boxes, bool check);                 // x_ from v_
  void evaluate(const Map& map, const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes);  // v_, x_
  void write(const AgentBoxes& boxes, Vector& u, Matrix& states, Matrix& inputs);
  bool certified(const Constraints& c, const AgentBoxes& boxes);      // v_ (and x_) is the optimum
  bool answer(const Map& map, const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes);

  int capacity_;
  CondensedQpView qp_;
  std::vector<Map> maps_;  // newest first
  long built_ = 0;
  Vector v_, ds_;          // scratch: [u; λ], s − s0
  Vector input_lo_, input_hi_;  // the input boxes less / plus the certificate's tolerance
  Matrix x_;               // scratch: rolled-out states
  WorkingSetKey next_key_, current_key_;  // scratch of predict()
  Constraints work_;
  std::vector<double> work_bw_, gram_column_;
  Vector r_, z_, u_;         // scratch of the dual method: S⁻¹Aw H⁻¹n_p, the primal direction, u
  std::vector<double> lam_;  // the dual method's multipliers of work_ (signed as in v_)
  UpdatableCholesky factor_;
  Vector q_, qs_;            // scratch: H⁻¹ g(s) or H⁻¹G (s − s0); predict()'s H⁻¹ g(s)
  // H⁻¹Γ_rᵀ per row r of Γ, computed the first time a working set holds r (until the next
  // reset: a new Hessian): the active-set steps visit several working sets per call that
  // share most of their rows.
  Matrix row_columns_;
  std::vector<unsigned char> row_column_ready_;
  const Constraints* answered_ = nullptr;  // the working set of the last answer (its λ in v_)
  bool extra_rows_hold(bool complementary, const Constraints& c) const;  // the general rows at v_
};

}  // namespace turboadmm::detail
