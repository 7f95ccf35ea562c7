#pragma once
// Type-II Anderson acceleration of a fixed-point map z ↦ T(z) (Walker & Ni 2011; Zhang,
// O'Donoghue & Boyd 2020), memory m. Given the last step (z, T z), propose
//   z⁺ = T z − ΔF γ,   γ = argmin ‖g − ΔG γ‖ (+ a relative Tikhonov term),
// where g = T z − z, and the columns of ΔG / ΔF are the differences of successive g / T z.
//
// The state is cut into segments (the ADMM loop's: chunks of active pairs), so that the threads that
// update the pairs also do the long vector work, each on its own segments:
//   begin_step()                     serial, before the step;
//   absorb(segment, z, tz, partial)  any thread, disjoint segments: g, the new differences,
//                                    and the segment's partial sums (partial_size() doubles);
//   commit(partials)                 serial: the partial sums, added in segment order (so the
//                                    result never depends on the thread count), give γ;
//   propose(segment, tz, out)        any thread: out = T z − ΔF γ on the segment.
// Segments should be long enough (hundreds of entries) for the vectorized operations on them
// to pay. Storage is sized once (m differences of the largest state); nothing allocates after
// construction.

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

class AndersonAccelerator {
 public:
  AndersonAccelerator(Eigen::Index capacity, int memory, double regularization = 1e-10);

  // Forget the history (after the map changed: new normals, new elastic weight).
  void reset();
  // … and use the first `size` entries of the storage (≤ the constructor's capacity).
  void reset(Eigen::Index size);
  Eigen::Index size() const { return size_; }
  int memory() const { return memory_; }
  int columns() const { return columns_; }  // differences in the history
  int partial_size() const { return 2 + memory_; }

  // Serial, before a step's absorb() calls. A step absorbed but never committed (the caller
  // changed the map instead) leaves the history inconsistent: begin_step() then resets it.
  void begin_step();
  // Entries [offset, offset + length) of z and T z (the arrays' first entry is the segment's).
  // Writes ‖g‖² and the segment's pieces of the new Gram row and of Δgᵀg_prev into partial
  // (ΔGᵀg follows from them and the last step's: the history is read once per step).
  void absorb(Eigen::Index offset, Eigen::Index length, const double* z, const double* tz, double* partial);
  // Serial: `partial_sum` is the sum of every segment's partial. Returns ‖g‖ (the fixed-point
  // residual). After it, columns() > 0 means propose() extrapolates.
  double commit(const double* partial_sum);
  // out = T z − ΔF γ on the segment; out may alias tz.
  void propose(Eigen::Index offset, Eigen::Index length, const double* tz, double* out) const;

 private:
  int memory_;
  double regularization_;
  Eigen::Index size_;
  Matrix dG_, dF_;  // capacity × memory, ring
  Vector g_prev_, tz_prev_;  // g and T z of the last step absorbed
  Matrix gram_;  // ΔGᵀΔG, memory × memory
  Vector dGtg_, gamma_;  // ΔGᵀg of the last step (kept up to date, not recomputed), γ
  Matrix system_;
  bool has_previous_ = false;  // g_prev_ and tz_prev_ hold the last committed step
  bool absorbing_ = false;     // begin_step() called, commit() not yet
  int columns_ = 0, next_ = 0;
  int slot_ = -1, columns_after_ = 0;  // this step's column (−1: none written) and the count after it
};

}  // namespace turboadmm::detail
