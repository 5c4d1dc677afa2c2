// certify(): the paving of P, split until each leaf is decided or at the width limit.
#include "verify/certify/internal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "core/distributed.hpp"
#include "core/timing.hpp"

namespace qcd::verify {


/// On a box that is only partly physical: a witness at a vehicle that cannot
/// exist proves nothing (SPEC §8), so it is dropped, and a form violated only
/// by such witnesses, and not on the whole box, is undecided (the paving
/// splits it further).
namespace {

void drop_infeasible_witnesses(const CertifyOptions& o, CertBox* b) {
  std::vector<Witness> kept;
  for (const Witness& w : b->witnesses)
    if (inertia_feasible(w.point)) kept.push_back(w);
  if (kept.size() == b->witnesses.size()) return;
  b->witnesses = std::move(kept);
  for (int f = 0; f < kFormCount; ++f) {
    if (b->form_label[std::size_t(f)] != Label::violated || b->form_wholly_violated[std::size_t(f)]) continue;
    bool witnessed = false;
    for (const Witness& w : b->witnesses) witnessed = witnessed || w.form == f;
    if (!witnessed) b->form_label[std::size_t(f)] = Label::undecided;
  }
  b->label = selected_label(o, b->form_label);
}

/// A sum of leaf volumes, each 2^-depth of P (a split halves one dimension
/// of its box), counted exactly: per depth, carried into binary digits.
class DyadicSum {
 public:
  void add(int depth) {
    if (count_.size() <= std::size_t(depth)) count_.resize(std::size_t(depth) + 1, 0);
    ++count_[std::size_t(depth)];
  }
  /// The sum as a double: exact while the leaves' depths span at most 53
  /// levels, else rounded once per binary digit.
  double value() const {
    std::vector<std::uint64_t> c = count_;
    for (std::size_t d = c.size(); d-- > 1;) {
      c[d - 1] += c[d] >> 1;
      c[d] &= 1;
    }
    double v = 0.0;
    for (std::size_t d = c.size(); d-- > 0;) v += std::ldexp(double(c[d]), -int(d));
    return v;
  }

 private:
  std::vector<std::uint64_t> count_;
};

/// parts / total per label (holds, violated, undecided), so that the three
/// add to exactly 1 in double arithmetic in that order: each is the rounded
/// quotient except the last nonzero one, which is what the others leave.
/// With total = 1 and exact parts (the usual paving) nothing is rounded.
std::array<double, 3> label_fractions(const std::array<double, 3>& parts, double total) {
  std::array<double, 3> f{};
  if (!(total > 0.0)) return f;
  int last = -1;
  for (int l = 0; l < 3; ++l) {
    f[std::size_t(l)] = parts[std::size_t(l)] / total;
    if (parts[std::size_t(l)] > 0.0) last = l;
  }
  if (last < 0) return f;
  double others = 0.0;
  for (int l = 0; l < 3; ++l)
    if (l != last) others += f[std::size_t(l)];
  double& x = f[std::size_t(last)];
  x = std::max(0.0, 1.0 - others);
  const auto sum = [&] { return (f[0] + f[1]) + f[2]; };
  for (int k = 0; k < 8 && sum() != 1.0; ++k) x = std::nextafter(x, sum() < 1.0 ? 2.0 : 0.0);
  return f;
}

}  // namespace

bool CertBox::unresolved(bool seed_form, bool energy_form) const {
  for (int f = 0; f < kFormCount; ++f) {
    if (!(f == kFormSeed ? seed_form : energy_form)) continue;
    if (form_label[std::size_t(f)] == Label::undecided) return true;
    if (form_label[std::size_t(f)] == Label::violated && !form_wholly_violated[std::size_t(f)]) return true;
  }
  return false;
}


Certificate certify(const CertifyOptions& o, DplusCache* shared) {
  const auto t0 = Clock::now();
  Certificate cert;
  std::string why;
  if (!o.is_valid(&why)) {
    cert.message = "invalid options: " + why;
    return cert;
  }
  DplusCache local;
  DplusCache& cache = shared ? *shared : local;
  DplusCache::Impl& impl = cache_impl(cache);
  impl.check_envelope(o);
  const long entries0 = impl.total_entries(), boxes0 = impl.total_boxes(), checks0 = impl.total_checks();
  impl.deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.time_limit));
  impl.cut_short = false;
  struct Pending {
    ParamBox box;
    std::vector<std::array<bool, 2>> proved;
    int depth;
  };
  // The paving visits boxes breadth first (a box's children go behind every
  // box already waiting), so each level's boxes are all known when it
  // starts: a level is checked as one run of boxes (check_boxes shares it
  // out over threads and ranks, with the result of checking box after box),
  // then split.
  std::vector<Pending> level, next;
  level.push_back({o.box, std::vector<std::array<bool, 2>>(o.channels.size(), {false, false}), 0});
  auto last_report = Clock::now();
  auto decided = [&](Label l) {
    double v = 0.0;
    for (const CertBox& b : cert.boxes)
      if (b.label == l) v += b.box.volume_fraction(o.box);
    return v;
  };
  const auto stop_reason = [&]() -> unsigned {
    unsigned r = stop_requested(o) || distributed_local_stop().load() ? kStopInterrupt : 0u;
    if (seconds_since(t0) > o.time_limit) r |= kStopTimeLimit;
    return r;
  };
  std::size_t left = 0;  // the first box of `level` not examined when the paving stopped
  while (!level.empty()) {
    const long room = o.max_boxes - cert.boxes_examined;
    if (room <= 0) break;
    const std::size_t take = std::min(level.size(), std::size_t(room));
    std::vector<Feasibility> feasibility(take);
    std::vector<BoxTask> tasks(take);
    for (std::size_t i = 0; i < take; ++i) {
      feasibility[i] = inertia_feasibility(level[i].box);
      tasks[i] = {&level[i].box, &level[i].proved, feasibility[i] == Feasibility::none};
    }
    BoxRun run = check_boxes(o, tasks, impl, DplusMode::decide, stop_reason);
    for (std::size_t i = 0; i < run.boxes.size(); ++i) {
      Pending& item = level[i];
      ++cert.boxes_examined;
      if (feasibility[i] == Feasibility::none) {  // no vehicle here: no check, no split
        CertBox b;
        b.box = item.box;
        b.depth = item.depth;
        b.label = Label::infeasible;
        b.form_label = {Label::infeasible, Label::infeasible};
        cert.boxes.push_back(std::move(b));
        continue;
      }
      CertBox b = std::move(run.boxes[i]);
      b.depth = item.depth;
      if (feasibility[i] == Feasibility::partial) drop_infeasible_witnesses(o, &b);
      // Split when a selected form is unresolved and the box is wider than the limit.
      int split = -1;
      double widest = 0.0;
      for (int j = 0; j < kParamCount; ++j) {
        if (!enters(j) || !(o.box.upper[j] > o.box.lower[j])) continue;
        const double w = (item.box.upper[j] - item.box.lower[j]) / (o.box.upper[j] - o.box.lower[j]);
        if (w > widest) {
          widest = w;
          split = j;
        }
      }
      // A partly physical leaf is not split for that alone (the paper vehicle
      // lies 6 % from Jxx + Jyy = Jzz: a box of inertias would be paved along
      // that surface): it counts as physical, its proof covers its physical
      // part and its witnesses are physical (drop_infeasible_witnesses).
      const bool undecided = b.unresolved(o.seed_form, o.energy_form);
      // The slack keeps a box of exactly the limit's width (up to rounding of
      // the quotient) from being split once more.
      if (undecided && split >= 0 && widest > o.width_limit * (1.0 + 1e-9)) {
        std::vector<std::array<bool, 2>> proved = item.proved;
        for (std::size_t j = 0; j < b.channels.size(); ++j) {
          proved[j][0] = b.channels[j].lambda.label == Label::holds;
          proved[j][1] = b.channels[j].k.label == Label::holds;
        }
        const double mid = 0.5 * (item.box.lower[split] + item.box.upper[split]);
        Pending lo{item.box, proved, item.depth + 1}, hi{item.box, proved, item.depth + 1};
        lo.box.upper[split] = mid;
        hi.box.lower[split] = mid;
        next.push_back(std::move(lo));
        next.push_back(std::move(hi));
      } else {
        cert.boxes.push_back(std::move(b));
      }
      if (o.progress && seconds_since(last_report) > 1.0) {
        last_report = Clock::now();
        o.progress({cert.boxes_examined, decided(Label::holds), decided(Label::violated), decided(Label::undecided),
                    seconds_since(t0)});
      }
    }
    if (run.interrupted || run.timed_out || run.boxes.size() < take) {
      cert.timed_out = run.timed_out && !run.interrupted;
      left = run.boxes.size();
      break;
    }
    if (take < level.size()) {  // the box budget ends inside this level
      left = take;
      break;
    }
    level = std::move(next);
    next.clear();
  }
  // Boxes left when stopping: undecided leaves, unexamined (in the order they were waiting).
  std::size_t waiting = 0;
  const auto leave = [&](Pending& item) {
    CertBox b;
    b.box = item.box;
    b.depth = item.depth;
    cert.boxes.push_back(std::move(b));
    ++waiting;
  };
  for (std::size_t i = left; i < level.size(); ++i) leave(level[i]);
  for (Pending& item : next) leave(item);
  // The sub-searches are the same on every rank: so are the counters.
  cert.bound_entries = impl.total_entries() - entries0;
  cert.bound_boxes = impl.total_boxes() - boxes0;
  cert.bound_calls = impl.total_checks() - checks0;
  if (impl.cut_short && !stop_requested(o)) cert.timed_out = true;
  cert.partial = waiting > 0 || impl.cut_short;
  // Fractions of the physical part of P (all of it when no leaf is
  // infeasible), summed exactly from the leaves' depths, so that each
  // triple (holds, violated, undecided) adds to 1 as written.
  DyadicSum infeasible, unresolved;
  std::array<std::array<DyadicSum, 3>, 3> by_label;  // [seed, energy, selected][label]
  for (const CertBox& b : cert.boxes) {
    if (b.label == Label::infeasible) {
      infeasible.add(b.depth);
      continue;
    }
    by_label[0][std::size_t(b.form_label[0])].add(b.depth);
    by_label[1][std::size_t(b.form_label[1])].add(b.depth);
    by_label[2][std::size_t(b.label)].add(b.depth);
    if (b.unresolved(o.seed_form, o.energy_form)) unresolved.add(b.depth);
  }
  cert.volume_infeasible = infeasible.value();
  std::array<double, 3> selected{};
  for (int l = 0; l < 3; ++l) selected[std::size_t(l)] = by_label[2][std::size_t(l)].value();
  const double physical = (selected[0] + selected[1]) + selected[2];
  for (int f = 0; f < 3; ++f) {
    std::array<double, 3> parts{};
    for (int l = 0; l < 3; ++l) parts[std::size_t(l)] = by_label[std::size_t(f)][std::size_t(l)].value();
    cert.volume[std::size_t(f)] = label_fractions(parts, physical);
  }
  cert.volume_unresolved = physical > 0.0 ? std::min(1.0, unresolved.value() / physical) : 0.0;
  auto verdict_of = [&](int f) {
    Label l = Label::holds;
    for (const CertBox& b : cert.boxes)
      if (b.label != Label::infeasible) combine(&l, f < 2 ? b.form_label[std::size_t(f)] : b.label);
    return l;
  };
  cert.form_verdict = {verdict_of(0), verdict_of(1)};
  cert.verdict = verdict_of(2);
  cert.seconds = seconds_since(t0);
  cert.message = stop_requested(o)   ? "interrupted: boxes left are undecided"
                 : cert.timed_out    ? "stopped by the time_limit safety net: boxes left are undecided"
                 : cert.partial      ? "stopped at the box budget (max_boxes) with boxes left"
                                     : "ok";
  if (o.progress)
    o.progress({cert.boxes_examined, cert.volume[2][0], cert.volume[2][1], cert.volume[2][2], cert.seconds});
  return cert;
}

std::string Certificate::brief_report() const {
  // The volumes per form and for the selected forms together, each named, so
  // that the line agrees with the report (issue 19).
  char line[640];
  std::snprintf(line, sizeof line,
                "verdict %s (seed form %s, energy form %s); %zu leaves, %ld boxes examined, %ld d+ brackets "
                "(%ld sub-searches, %ld branch-and-bound boxes), %.2f s; share of P where the selected forms "
                "together hold %.1f %%, are violated %.1f %%, undecided %.1f %% (seed form holds %.1f %%, energy "
                "form %.1f %%)%s\n",
                std::string(label_name(verdict)).c_str(), std::string(label_name(form_verdict[0])).c_str(),
                std::string(label_name(form_verdict[1])).c_str(), boxes.size(), boxes_examined, bound_calls,
                bound_entries, bound_boxes, seconds, 100.0 * volume[2][0], 100.0 * volume[2][1],
                100.0 * volume[2][2], 100.0 * volume[0][0], 100.0 * volume[1][0], partial ? " (partial)" : "");
  return line;
}

}  // namespace qcd::verify
