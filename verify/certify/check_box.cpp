// The check of one box: the λ and k inequalities of SPEC §8 on it.
#include "verify/certify/internal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "core/bytes.hpp"
#include "core/distributed.hpp"
#include "core/parallel.hpp"

namespace qcd::verify {


/// A box's label over the selected forms together.
Label detail::selected_label(const CertifyOptions& o, const std::array<Label, kFormCount>& form_label) {
  Label l = Label::holds;
  if (o.seed_form) combine(&l, form_label[kFormSeed]);
  if (o.energy_form) combine(&l, form_label[kFormEnergy]);
  return l;
}

namespace {

/// One channel's part of a box's check: its λ and k inequalities and the
/// witnesses of those it violates.
struct ChannelPart {
  ChannelCheck check;
  std::vector<Witness> witnesses;
};

ChannelPart check_channel(const CertifyOptions& o, const ParamBox& box, std::array<bool, 2> proved,
                          DplusCache::Impl& cache, DplusMode mode, Channel ch, Speculation* ahead) {
  ChannelPart part;
  const CertGains& g = o.gains[ch];
  ChannelCheck& c = part.check;
  c.channel = ch;
  c.dplus_lower = c.dplus_upper = std::nan("");
  // SPEC §8, seed λ form: λ > 1/(β kd) on the whole box.
  const Interval rhs = Interval(1.0) / (channel_beta(ch, box) * Interval(g.kd));
  c.lambda.lhs = g.lambda;
  c.lambda.rhs = rhs.upper();
  if (proved[0]) {
    c.lambda.label = Label::holds;
    c.lambda.skipped = true;
  } else if (g.lambda > rhs.upper()) {
    c.lambda.label = Label::holds;
  } else {
    // The witness where β is smallest, or, when no vehicle exists there (the
    // inertia triangle, SPEC §8), the first physical one of the box's centre
    // and corners that still fails: a witness at a vehicle that cannot exist
    // is dropped by the paving.
    ParamPoint pw = beta_minimiser(ch, box);
    double r = 1.0 / (channel_beta(ch, pw) * g.kd);
    if (g.lambda <= r && !inertia_feasible(pw))
      for (const ParamPoint& q : {box.midpoint(), box.lower, box.upper}) {
        const double rq = 1.0 / (channel_beta(ch, q) * g.kd);
        if (inertia_feasible(q) && g.lambda <= rq) {
          pw = q;
          r = rq;
          break;
        }
      }
    if (g.lambda <= r) {
      c.lambda.label = Label::violated;
      c.lambda_fails_everywhere = g.lambda <= rhs.lower();
      if (o.seed_form) part.witnesses.push_back({pw, ch, "lambda", kFormSeed, g.lambda, r, {}});
    }
  }
  // k > d⁺/β: k·min β > d⁺(B).
  c.k.lhs = (Interval(g.k) * channel_beta(ch, box)).lower();
  if (proved[1] && mode == DplusMode::decide) {
    c.k.label = Label::holds;
    c.k.skipped = true;
    return part;
  }
  const KDecision d = refine_k(o, ch, box, cache, mode, c.k.lhs, ahead);
  if (ahead && !ahead->valid) return part;
  c.dplus_lower = d.lower;
  c.dplus_upper = d.upper;
  c.k.rhs = d.upper;
  c.has_dplus_witness = d.witness.valid;
  if (d.witness.valid) c.dplus_witness = d.witness.z;
  if (d.upper < c.k.lhs) {
    c.k.label = Label::holds;
    return part;
  }
  if (!d.witness.valid) return part;
  // The witness z attains |d_i(z)| ≥ lower; it violates at its own p when |d_i(z)| ≥ k β(p).
  const ParamPoint& pw = d.witness.p;
  const auto [lhs, lhs_upper] = k_beta(g, ch, pw);
  if (!(d.witness.d_lower >= lhs_upper && d.witness.d >= lhs)) return part;
  c.k.label = Label::violated;
  // Fails on all of B when k·max β ≤ min over p ∈ B of |d_i| at the witness's (t, x, u).
  Coordinates<Interval> zi;
  for (int v = 0; v < kVarCount; ++v) zi[v] = Interval(d.witness.z[v]);
  for (int q = 0; q < kParamCount; ++q)
    if (enters(q) && !is_range_param(q)) zi[var_of(q)] = Interval(box.lower[q], box.upper[q]);
  zi[kVarNoise] = Interval(std::min(d.witness.z[kVarNoise], box.lower[kPASn]));
  zi[kVarWind] = Interval(std::min(d.witness.z[kVarWind], box.lower[kPWind]));
  const Interval dz = lumped_disturbance<Interval>(o.envelope.model, ch, zi);
  c.k_fails_everywhere = (Interval(g.k) * channel_beta(ch, box)).upper() <= mignitude(dz);
  for (int f = 0; f < kFormCount; ++f)
    if (f == kFormSeed ? o.seed_form : o.energy_form)
      part.witnesses.push_back({pw, ch, "k", f, lhs, d.witness.d, d.witness.z});
  return part;
}

/// The box's check from its channels' parts (in o.channels' order): the
/// energy form's λ > 0, the ultimate bounds, the labels.
CertBox assemble(const CertifyOptions& o, const ParamBox& box, std::vector<ChannelPart>&& parts) {
  CertBox out;
  out.box = box;
  const std::size_t n = o.channels.size();
  out.channels.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    out.channels[j] = parts[j].check;
    for (Witness& w : parts[j].witnesses) out.witnesses.push_back(std::move(w));
  }
  // Energy form: any λ > 0.
  for (std::size_t j = 0; j < n; ++j) {
    const Channel ch = o.channels[j];
    const CertGains& g = o.gains[ch];
    ChannelCheck& c = out.channels[j];
    const double dp = c.dplus_upper;
    c.ultimate_bound = g.lambda > 0.0 ? (Interval(g.k) / Interval(g.lambda) +
                                         Interval(std::isnan(dp) ? 0.0 : dp) /
                                             (channel_beta(ch, box) * Interval(g.lambda)))
                                            .upper()
                                      : kInf;
    if (std::isnan(dp)) c.ultimate_bound = std::nan("");
    if (!(g.lambda > 0.0) && o.energy_form)
      out.witnesses.push_back({box.midpoint(), ch, "lambda_positive", kFormEnergy, g.lambda, 0.0, {}});
  }
  Label seed = Label::holds, energy = Label::holds;
  for (const ChannelCheck& c : out.channels) {
    combine(&seed, c.lambda.label);
    combine(&seed, c.k.label);
    combine(&energy, c.k.label);
    if (!(o.gains[c.channel].lambda > 0.0)) energy = Label::violated;
  }
  out.form_label = {seed, energy};
  for (const ChannelCheck& c : out.channels) {
    if (c.lambda_fails_everywhere || c.k_fails_everywhere) out.form_wholly_violated[kFormSeed] = true;
    if (c.k_fails_everywhere || !(o.gains[c.channel].lambda > 0.0)) out.form_wholly_violated[kFormEnergy] = true;
  }
  out.wholly_violated = (o.seed_form && out.form_wholly_violated[kFormSeed]) ||
                        (o.energy_form && out.form_wholly_violated[kFormEnergy]);
  out.label = selected_label(o, out.form_label);
  return out;
}

// A channel's part in the bytes the ranks exchange, compactly (a paving's
// level can hold 10⁵ boxes): the ultimate bound is left out (assemble()
// computes it), the d⁺ witness only when there is one, and a witness's
// (t, x, u, p) coordinates by reference when they are the d⁺ witness (a k
// witness's always are) and its point and sides by reference when they are
// the previous witness's (the k witness of the second form).
void put_part(ByteWriter& w, const ChannelPart& p) {
  const ChannelCheck& c = p.check;
  w.put(c.channel).put(c.lambda).put(c.k).put(c.lambda_fails_everywhere).put(c.k_fails_everywhere);
  w.put(c.dplus_lower).put(c.dplus_upper).put(c.has_dplus_witness);
  if (c.has_dplus_witness) w.put(c.dplus_witness);
  w.put(std::uint32_t(p.witnesses.size()));
  const Witness* previous = nullptr;
  for (const Witness& x : p.witnesses) {
    const bool same = previous && x.inequality == previous->inequality && x.point == previous->point &&
                      x.channel == previous->channel && x.lhs == previous->lhs && x.rhs == previous->rhs &&
                      x.coordinates == previous->coordinates;
    const bool at_dplus = c.has_dplus_witness && x.coordinates == c.dplus_witness;
    w.put(char(same)).put(x.form);
    if (!same) {
      w.put(x.point).put(x.channel).put(x.inequality).put(x.lhs).put(x.rhs).put(char(at_dplus));
      if (!at_dplus) w.put(x.coordinates);
    }
    previous = &x;
  }
}

ChannelPart get_part(ByteReader& r) {
  ChannelPart p;
  ChannelCheck& c = p.check;
  r.get(c.channel);
  r.get(c.lambda);
  r.get(c.k);
  r.get(c.lambda_fails_everywhere);
  r.get(c.k_fails_everywhere);
  r.get(c.dplus_lower);
  r.get(c.dplus_upper);
  r.get(c.has_dplus_witness);
  if (c.has_dplus_witness) r.get(c.dplus_witness);
  p.witnesses.resize(r.get<std::uint32_t>());
  for (std::size_t k = 0; k < p.witnesses.size(); ++k) {
    Witness& x = p.witnesses[k];
    const char same = r.get<char>();
    const int form = r.get<int>();
    if (same) {
      x = p.witnesses[k - 1];
    } else {
      r.get(x.point);
      r.get(x.channel);
      r.get(x.inequality);
      r.get(x.lhs);
      r.get(x.rhs);
      if (r.get<char>()) x.coordinates = c.dplus_witness;
      else r.get(x.coordinates);
    }
    x.form = form;
  }
  return p;
}

/// Each box's channels all assembled: the checks in o.channels' order (the
/// skipped channels' made now: they read no sub-search).
void assemble_all(const CertifyOptions& o, const std::vector<BoxTask>& tasks, DplusCache::Impl& cache, DplusMode mode,
                  std::vector<std::vector<std::optional<ChannelPart>>>& done, BoxRun* run, std::size_t complete) {
  const std::size_t n = o.channels.size();
  run->boxes.resize(complete);
  parallel_for(int(complete), o.threads, [&](int i) {
    const std::size_t b = std::size_t(i);
    if (tasks[b].skip) return;
    std::vector<ChannelPart> parts(n);
    for (std::size_t j = 0; j < n; ++j)
      parts[j] = done[b][j] ? std::move(*done[b][j])
                            : check_channel(o, *tasks[b].box, (*tasks[b].proved)[j], cache, mode, o.channels[j], nullptr);
    run->boxes[b] = assemble(o, *tasks[b].box, std::move(parts));
  });
}

/// In one process: each channel's boxes in order on one of o.threads
/// threads (a channel's sub-searches are its own, so this is checking box
/// after box). Nothing is made twice.
BoxRun check_in_turn(const CertifyOptions& o, const std::vector<BoxTask>& tasks, DplusCache::Impl& cache,
                     DplusMode mode, const std::function<unsigned()>& stop) {
  const std::size_t n = o.channels.size(), count = tasks.size();
  std::vector<std::vector<std::optional<ChannelPart>>> done(count, std::vector<std::optional<ChannelPart>>(n));
  std::vector<std::size_t> reached(n, count);
  std::vector<unsigned> why(n, 0u);
  parallel_for(int(n), o.threads, [&](int q) {
    const std::size_t j = std::size_t(q);
    for (std::size_t i = 0; i < count; ++i) {
      if (stop && (why[j] = stop())) {
        reached[j] = i;
        return;
      }
      if (tasks[i].skip || ((*tasks[i].proved)[j][1] && mode == DplusMode::decide)) continue;
      done[i][j] = check_channel(o, *tasks[i].box, (*tasks[i].proved)[j], cache, mode, o.channels[j], nullptr);
    }
  });
  BoxRun run;
  std::size_t complete = count;
  for (std::size_t j = 0; j < n; ++j) {
    complete = std::min(complete, reached[j]);
    run.interrupted = run.interrupted || (why[j] & kStopInterrupt);
    run.timed_out = run.timed_out || (why[j] & kStopTimeLimit);
  }
  assemble_all(o, tasks, cache, mode, done, &run, complete);
  return run;
}

/// Under MPI (or with o.check_ahead): see check_boxes.
BoxRun check_ahead_of_turn(const CertifyOptions& o, const std::vector<BoxTask>& tasks, DplusCache::Impl& cache,
                           DplusMode mode, const std::function<unsigned()>& stop) {
  const std::size_t n = o.channels.size(), count = tasks.size();
  const auto checked = [&](std::size_t i, std::size_t j) {
    return !tasks[i].skip && !((*tasks[i].proved)[j][1] && mode == DplusMode::decide);
  };
  // The sub-searches the run will read, created first, in box order (on
  // every rank; one thread per channel: a channel's are its own), so that
  // the checks made ahead find them.
  parallel_for(int(n), o.threads, [&](int j) {
    for (std::size_t i = 0; i < count; ++i)
      if (checked(i, std::size_t(j))) create_entries(o, o.channels[std::size_t(j)], *tasks[i].box, cache);
  });

  struct Ahead {
    Speculation s;
    long refinements = 0;  // the channel's, when it was made
    ChannelPart part;
  };
  std::vector<std::vector<Ahead>> ahead(count, std::vector<Ahead>(n));
  std::vector<std::vector<char>> wanted(count, std::vector<char>(n));  // to check ahead (again)
  for (std::size_t i = 0; i < count; ++i)
    for (std::size_t j = 0; j < n; ++j) wanted[i][j] = checked(i, j);
  std::vector<std::vector<std::optional<ChannelPart>>> done(count, std::vector<std::optional<ChannelPart>>(n));
  BoxRun run;
  std::size_t complete = count;  // boxes before it were checked ahead on every rank
  // Without `stop` (one box: the nominal point's) the run is not stopped:
  // an interrupt only cuts its refinements short.
  const std::atomic<bool>* interrupt = stop ? o.interrupt : nullptr;

  // Checks ahead the wanted channels of boxes [from, to), with
  // distributed_for (in one process too: CertifyOptions::check_ahead). An
  // item's bytes: 'S' and the stop bits (not checked), else per wanted
  // channel whether the check is valid, the refinement count it was made at,
  // the check and the entries it read.
  const auto check_ahead = [&](std::size_t from, std::size_t to) {
    std::vector<int> items;
    for (std::size_t i = from; i < std::min(to, complete); ++i)
      if (std::find(wanted[i].begin(), wanted[i].end(), char(1)) != wanted[i].end()) items.push_back(int(i));
    std::vector<char> got(items.size(), 0);
    distributed_for(
        int(items.size()), o.threads, interrupt,
        [&](int k) -> std::optional<std::string> {
          const std::size_t i = std::size_t(items[std::size_t(k)]);
          ByteWriter w;
          if (const unsigned bits = stop ? stop() : 0u) {
            w.put('S').put(bits);
            return w.take();
          }
          w.put('R');
          for (std::size_t j = 0; j < n; ++j) {
            if (!wanted[i][j]) continue;
            const Channel ch = o.channels[j];
            Speculation sp;
            const long at = cache.refinements[std::size_t(ch)];
            const ChannelPart part = check_channel(o, *tasks[i].box, (*tasks[i].proved)[j], cache, mode, ch, &sp);
            w.put(char(sp.valid)).put(at);
            if (sp.valid) {
              put_part(w, part);
              w.put(sp.entries);
            }
          }
          return w.take();
        },
        [&](int k, const std::string& bytes) {
          const std::size_t i = std::size_t(items[std::size_t(k)]);
          ByteReader r(bytes);
          got[std::size_t(k)] = r.get<char>();
          if (got[std::size_t(k)] == 'S') {
            const unsigned bits = r.get<unsigned>();
            run.interrupted = run.interrupted || (bits & kStopInterrupt);
            run.timed_out = run.timed_out || (bits & kStopTimeLimit);
            return;
          }
          for (std::size_t j = 0; j < n; ++j) {
            if (!wanted[i][j]) continue;
            Ahead& a = ahead[i][j];
            a.s.valid = r.get<char>();
            r.get(a.refinements);
            a.s.entries.clear();
            if (a.s.valid) {
              a.part = get_part(r);
              r.get(a.s.entries);
            }
            wanted[i][j] = 0;
          }
        });
    // The run ends at the first box not checked (interrupted, or its stop bits).
    for (std::size_t k = 0; k < items.size(); ++k)
      if (got[k] != 'R') {
        if (got[k] == 0) run.interrupted = true;  // 'S': its stop bits are in run
        complete = std::min(complete, std::size_t(items[k]));
        break;
      }
  };

  check_ahead(0, count);
  // In turn. A check made ahead is stale when a sub-search it read has been
  // refined since (valid or not, it read the entries it names).
  const auto stale = [&](std::size_t k, std::size_t j) {
    const Ahead& a = ahead[k][j];
    for (std::uint32_t id : a.s.entries)
      if (cache.by_id[std::size_t(o.channels[j])][id]->refined_at > a.refinements) return true;
    return false;
  };
  for (std::size_t i = 0; i < complete;) {
    bool again = false;
    for (std::size_t j = 0; j < n; ++j) {
      if (!checked(i, j) || done[i][j]) continue;
      const Channel ch = o.channels[j];
      Ahead& a = ahead[i][j];
      if (stale(i, j)) {
        again = true;  // made against sub-searches refined since
      } else if (a.s.valid) {
        ++cache.checks[std::size_t(ch)];  // as check_channel would count it, made now
        done[i][j] = std::move(a.part);
      } else {
        // It gave up where it would refine, against what it would read now: made in turn.
        done[i][j] = check_channel(o, *tasks[i].box, (*tasks[i].proved)[j], cache, mode, ch, nullptr);
      }
    }
    if (again) {
      // Every later check that no longer holds, again, against the
      // sub-searches as they are now. (Up to the next check that will
      // refine only would check fewer boxes again, but in many more rounds:
      // under MPI each round is a distributed_for, and that was slower.)
      for (std::size_t k = i; k < complete; ++k)
        for (std::size_t j = 0; j < n; ++j)
          if (checked(k, j) && !done[k][j] && stale(k, j)) wanted[k][j] = 1;
      check_ahead(i, complete);
      continue;
    }
    ++i;
  }
  assemble_all(o, tasks, cache, mode, done, &run, complete);
  return run;
}

}  // namespace

BoxRun detail::check_boxes(const CertifyOptions& o, const std::vector<BoxTask>& tasks, DplusCache::Impl& cache,
                           DplusMode mode, const std::function<unsigned()>& stop) {
  cache.check_envelope(o);
  cache.ensure_relevance(o);
  const bool alone = distributed_size() == 1;
  cache.responsive = alone;
  BoxRun run = alone && !o.check_ahead ? check_in_turn(o, tasks, cache, mode, stop)
                                       : check_ahead_of_turn(o, tasks, cache, mode, stop);
  if (run.interrupted && o.interrupt) const_cast<std::atomic<bool>*>(o.interrupt)->store(true);
  return run;
}

CertBox check_box(const CertifyOptions& o, const ParamBox& box, const std::vector<std::array<bool, 2>>& proved,
                  DplusCache& cache, DplusMode mode) {
  BoxRun run = check_boxes(o, {BoxTask{&box, &proved, false}}, cache_impl(cache), mode, nullptr);
  if (run.boxes.size() != 1) throw std::logic_error("check_box: the box was not checked");
  return std::move(run.boxes.front());
}

}  // namespace qcd::verify
