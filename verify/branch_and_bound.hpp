#pragma once
/// Interval branch-and-bound: a rigorous upper bound, and a witnessed lower
/// bound, of the maximum of a function over a box (SPEC §8).
///
/// Best-first: the box with the largest upper bound is split next. Each box
/// is bounded by the tighter of the natural interval extension and the
/// mean-value (centred) form f(c) + ∇f(B)·(B − c), with ∇f(B) the interval
/// enclosure of the gradient; where a partial derivative has one sign on the
/// whole box the maximum lies on the corresponding face and the box is
/// collapsed onto it (monotonicity test). The split coordinate is the one
/// with the largest smear |∂f/∂z_k|(B)·width_k — the widest dimension
/// weighted by how much the function changes along it, so coordinates it does
/// not depend on are never split; where the gradient is unbounded, the widest
/// relative dimension. Boxes whose upper bound is ≤ the incumbent lower
/// bound are pruned, and so are boxes that hold no feasible point
/// (BoxObjective::feasibility). Resumable: run() processes a budget of boxes and can be
/// called again, so that callers interleave several searches.
#include <queue>
#include <vector>

#include "core/param_registry.hpp"
#include "verify/interval.hpp"

namespace qcd::verify {

/// What the branch-and-bound needs of the function f to maximise.
class BoxObjective {
 public:
  virtual ~BoxObjective() = default;
  virtual int dimension() const = 0;
  /// Encloses f and its gradient over the box (box.size() == dimension()).
  virtual void enclose(const std::vector<Interval>& box, Interval* value, std::vector<Interval>* gradient) const = 0;
  /// Encloses the value of f at the point z (an interval containing the real f(z)).
  virtual Interval enclose_point(const std::vector<double>& z) const = 0;
  /// Where the maximum is sought: the part of a box that satisfies the
  /// problem's constraints (SPEC §8's physical vehicles). A box with none is
  /// dropped; on a partly feasible box no face is collapsed (the face could
  /// be infeasible where the rest is not) and only feasible points witness.
  virtual Feasibility feasibility(const std::vector<Interval>&) const { return Feasibility::whole; }
};

class BranchAndBound {
 public:
  BranchAndBound(const BoxObjective& f, std::vector<Interval> box);

  /// A candidate point (inside the box): its rigorous value may raise the lower bound.
  void offer_point(const std::vector<double>& z);
  /// A lower bound on the maximum known from elsewhere (used to prune, no witness).
  void offer_lower_bound(double lower);

  /// Splits up to `budget` boxes; returns how many boxes were evaluated.
  long run(long budget);

  /// Rigorous upper bound of max f over the box (+inf when unbounded). It
  /// does not include offered lower bounds: a box pruned by one contributes
  /// its own upper bound.
  double upper() const;
  /// Pruning bound: the larger of witness_value() and any offered lower bound.
  double lower() const { return lower_; }
  /// Rigorous lower bound of f at witness() (−inf before any point).
  double witness_value() const { return witness_value_; }
  bool has_witness() const { return has_witness_; }
  const std::vector<double>& witness() const { return witness_; }
  /// Boxes evaluated so far.
  long boxes() const { return boxes_; }
  /// No box left to split: upper() is final.
  bool exhausted() const { return queue_.empty(); }

 private:
  struct Node {
    std::vector<Interval> box;
    std::vector<Interval> gradient;
    double upper;
    bool gradient_finite;
    bool operator<(const Node& o) const { return upper < o.upper; }
  };
  Node evaluate(std::vector<Interval> box);
  void push(Node node);
  int split_dimension(const Node& node) const;

  const BoxObjective& f_;
  std::vector<double> root_width_;
  std::priority_queue<Node> queue_;
  double lower_;
  double witness_value_;
  double final_upper_;  ///< largest bound of boxes that cannot be split further
  double pruned_upper_;  ///< largest bound of boxes pruned (≤ the pruning bound then)
  bool has_witness_ = false;
  std::vector<double> witness_;
  long boxes_ = 0;
};

}  // namespace qcd::verify
