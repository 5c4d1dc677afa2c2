#include "verify/branch_and_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace qcd::verify {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double finite_or_inf(double upper) { return std::isnan(upper) ? kInf : upper; }
bool is_finite(const Interval& x) { return std::isfinite(x.lower()) && std::isfinite(x.upper()); }
double magnitude(const Interval& x) { return std::max(std::abs(x.lower()), std::abs(x.upper())); }
}  // namespace

BranchAndBound::BranchAndBound(const BoxObjective& f, std::vector<Interval> box)
    : f_(f), lower_(-kInf), witness_value_(-kInf), final_upper_(-kInf), pruned_upper_(-kInf) {
  root_width_.resize(box.size());
  for (std::size_t k = 0; k < box.size(); ++k) root_width_[k] = box[k].upper() - box[k].lower();
  push(evaluate(std::move(box)));
}

namespace {
std::vector<Interval> point_box(const std::vector<double>& z) {
  std::vector<Interval> b;
  for (double v : z) b.push_back(Interval(v));
  return b;
}
}  // namespace

void BranchAndBound::offer_point(const std::vector<double>& z) {
  if (f_.feasibility(point_box(z)) != Feasibility::whole) return;  // not a point of the problem
  const Interval v = f_.enclose_point(z);
  if (std::isfinite(v.lower()) && v.lower() > witness_value_) {
    witness_value_ = v.lower();
    lower_ = std::max(lower_, witness_value_);
    witness_ = z;
    has_witness_ = true;
  }
}

void BranchAndBound::offer_lower_bound(double lower) {
  lower_ = std::max(lower_, lower);
}

BranchAndBound::Node BranchAndBound::evaluate(std::vector<Interval> box) {
  ++boxes_;
  const int n = int(box.size());
  Node node{std::move(box), std::vector<Interval>(n, Interval(0.0)), kInf, false};
  const Feasibility feasible = f_.feasibility(node.box);
  if (feasible == Feasibility::none) {  // no point of the problem here
    node.upper = -kInf;
    return node;
  }
  Interval value;
  // Monotonicity: collapse onto the face where the maximum must lie, then
  // re-enclose (at most n rounds; usually one or two). Not on a partly
  // feasible box: the face may be infeasible where the rest is not.
  for (int round = 0; round <= n; ++round) {
    f_.enclose(node.box, &value, &node.gradient);
    node.gradient_finite = std::all_of(node.gradient.begin(), node.gradient.end(), is_finite);
    if (!node.gradient_finite || feasible != Feasibility::whole) break;
    bool collapsed = false;
    for (int k = 0; k < n; ++k) {
      const Interval& b = node.box[k];
      if (!(b.upper() > b.lower())) continue;
      if (node.gradient[k].lower() >= 0.0) {
        node.box[k] = Interval(b.upper());
        collapsed = true;
      } else if (node.gradient[k].upper() <= 0.0) {
        node.box[k] = Interval(b.lower());
        collapsed = true;
      }
    }
    if (!collapsed) break;
  }
  std::vector<double> centre(n);
  for (int k = 0; k < n; ++k) centre[k] = boost::numeric::median(node.box[k]);
  // median may round; keep the centre inside the box.
  for (int k = 0; k < n; ++k) centre[k] = std::clamp(centre[k], node.box[k].lower(), node.box[k].upper());
  const Interval at_centre = f_.enclose_point(centre);
  double upper = finite_or_inf(value.upper());
  if (node.gradient_finite && is_finite(at_centre)) {
    Interval centred = at_centre;
    for (int k = 0; k < n; ++k) centred += node.gradient[k] * (node.box[k] - Interval(centre[k]));
    upper = std::min(upper, finite_or_inf(centred.upper()));
  }
  node.upper = upper;
  if (std::isfinite(at_centre.lower()) && at_centre.lower() > witness_value_ &&
      (feasible == Feasibility::whole || f_.feasibility(point_box(centre)) == Feasibility::whole)) {
    witness_value_ = at_centre.lower();
    lower_ = std::max(lower_, witness_value_);
    witness_ = centre;
    has_witness_ = true;
  }
  return node;
}

void BranchAndBound::push(Node node) {
  if (node.upper <= lower_) {  // pruned: its bound still counts toward upper()
    pruned_upper_ = std::max(pruned_upper_, node.upper);
    return;
  }
  bool splittable = false;
  for (const auto& b : node.box) {
    const double mid = boost::numeric::median(b);
    if (mid > b.lower() && mid < b.upper()) splittable = true;
  }
  if (!splittable) {
    final_upper_ = std::max(final_upper_, node.upper);
    return;
  }
  queue_.push(std::move(node));
}

int BranchAndBound::split_dimension(const Node& node) const {
  int best = -1;
  double best_score = 0.0;
  if (node.gradient_finite) {
    for (std::size_t k = 0; k < node.box.size(); ++k) {
      const Interval& b = node.box[k];
      const double mid = boost::numeric::median(b);
      if (!(mid > b.lower() && mid < b.upper())) continue;
      const double score = magnitude(node.gradient[k]) * (b.upper() - b.lower());
      if (score > best_score) {
        best_score = score;
        best = int(k);
      }
    }
  }
  if (best >= 0) return best;
  for (std::size_t k = 0; k < node.box.size(); ++k) {
    const Interval& b = node.box[k];
    const double mid = boost::numeric::median(b);
    if (!(mid > b.lower() && mid < b.upper())) continue;
    const double score = (b.upper() - b.lower()) / std::max(root_width_[k], 1e-300);
    if (best < 0 || score > best_score) {
      best_score = score;
      best = int(k);
    }
  }
  return best;
}

long BranchAndBound::run(long budget) {
  const long start = boxes_;
  while (!queue_.empty() && boxes_ - start < budget) {
    if (queue_.top().upper <= lower_) {  // everything left is pruned
      pruned_upper_ = std::max(pruned_upper_, queue_.top().upper);
      queue_ = {};
      break;
    }
    Node node = queue_.top();
    queue_.pop();
    const int k = split_dimension(node);
    const double mid = boost::numeric::median(node.box[k]);
    std::vector<Interval> left = node.box, right = std::move(node.box);
    left[k] = Interval(left[k].lower(), mid);
    right[k] = Interval(mid, right[k].upper());
    push(evaluate(std::move(left)));
    push(evaluate(std::move(right)));
  }
  return boxes_ - start;
}

double BranchAndBound::upper() const {
  double u = std::max({witness_value_, final_upper_, pruned_upper_});
  if (!queue_.empty()) u = std::max(u, queue_.top().upper);
  return u;
}

}  // namespace qcd::verify
