#include "core/requirements.hpp"

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <numbers>

namespace qcd {

namespace {

struct ParseFailure {
  std::size_t column;
  std::string message;
};

}  // namespace

/// Recursive descent over the grammar in requirements.hpp; every failure
/// names the 1-based column it was found at.
class FormulaParser {
 public:
  FormulaParser(std::string_view text, const std::vector<std::string>& signals, Requirement* out)
      : text_(text), signals_(signals), out_(out) {}

  void parse() {
    out_->root_ = formula();
    skip_space();
    if (pos_ < text_.size()) fail("unexpected '" + std::string(1, text_[pos_]) + "' after the end of the formula");
  }

 private:
  using Op = Requirement::Op;
  using Node = Requirement::Node;

  [[noreturn]] void fail(const std::string& message, std::size_t at = std::string::npos) const {
    throw ParseFailure{(at == std::string::npos ? pos_ : at) + 1, message};
  }
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  bool peek(std::string_view s) {
    skip_space();
    return text_.substr(pos_, s.size()) == s;
  }
  bool accept(std::string_view s) {
    if (!peek(s)) return false;
    pos_ += s.size();
    return true;
  }
  void expect(std::string_view s, const std::string& what) {
    if (!accept(s)) fail("expected " + what);
  }
  /// An identifier at the cursor (not consumed), or empty.
  std::string_view word() {
    skip_space();
    std::size_t e = pos_;
    while (e < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[e])) || text_[e] == '_')) ++e;
    if (e == pos_ || std::isdigit(static_cast<unsigned char>(text_[pos_]))) return {};
    return text_.substr(pos_, e - pos_);
  }
  bool accept_word(std::string_view w) {
    if (word() != w) return false;
    pos_ += w.size();
    return true;
  }
  int add(const Node& n) {
    out_->nodes_.push_back(n);
    return int(out_->nodes_.size()) - 1;
  }
  int binary(Op op, int a, int b) {
    Node n;
    n.op = op;
    n.a = a;
    n.b = b;
    return add(n);
  }

  /// A number with an optional unit: s, deg (× π/180), % (× 1/100).
  double number() {
    skip_space();
    char* end = nullptr;
    const std::string rest(text_.substr(pos_));  // strtod needs a terminated string
    const double v = std::strtod(rest.c_str(), &end);
    const std::size_t used = std::size_t(end - rest.c_str());
    if (used == 0 || !std::isfinite(v)) fail("expected a number");
    pos_ += used;
    if (accept("%")) return v / 100.0;
    const std::size_t save = pos_;
    if (accept_word("deg")) return v * std::numbers::pi / 180.0;
    if (accept_word("s")) return v;
    pos_ = save;
    return v;
  }
  bool at_number() {
    skip_space();
    if (pos_ >= text_.size()) return false;
    const char c = text_[pos_];
    return std::isdigit(static_cast<unsigned char>(c)) || (c == '.' && pos_ + 1 < text_.size() &&
                                                           std::isdigit(static_cast<unsigned char>(text_[pos_ + 1])));
  }
  /// A time bound: a number (s) or inf.
  double bound() {
    if (accept_word("inf")) return std::numeric_limits<double>::infinity();
    return number();
  }
  int signal_index(std::string_view name, std::size_t at) {
    for (std::size_t i = 0; i < signals_.size(); ++i)
      if (signals_[i] == name) return int(i);
    std::string list;
    for (const auto& s : signals_) list += (list.empty() ? "" : ", ") + s;
    fail("unknown signal '" + std::string(name) + "' (signals: " + list + ")", at);
  }

  // formula := conj ('or' conj)*
  int formula() {
    int a = conjunction();
    while (accept_word("or")) a = binary(Op::disjunction, a, conjunction());
    return a;
  }
  int conjunction() {
    int a = unary();
    while (accept_word("and")) a = binary(Op::conjunction, a, unary());
    return a;
  }
  int unary() {
    skip_space();
    const std::size_t at = pos_;
    if (accept_word("not")) {
      Node n;
      n.op = Op::negation;
      n.a = unary();
      return add(n);
    }
    if (accept_word("always") || accept_word("eventually")) {
      const bool always = text_.substr(at, 6) == "always";
      Node n;
      n.op = always ? Op::always : Op::eventually;
      if (accept("[")) {
        const std::size_t lo_at = pos_;
        n.lo = bound();
        expect(",", "',' between the interval's ends");
        n.hi = bound();
        expect("]", "']' closing the interval");
        if (n.lo < 0.0) fail("the interval must start at or after 0, found " + std::to_string(n.lo), lo_at);
        if (n.hi < n.lo) fail("an interval [a, b] with b >= a, found b < a", lo_at);
      }
      n.a = unary();
      return add(n);
    }
    if (accept_word("settle")) return settle(at);
    // '(' formula ')' or a predicate whose left side starts with '('
    if (peek("(")) {
      const std::size_t save = pos_;
      const std::size_t nodes = out_->nodes_.size();
      try {
        pos_ += 1;
        const int f = formula();
        expect(")", "')'");
        // A parenthesised formula is not followed by a comparison.
        if (!peek("<") && !peek(">") && !peek("+") && !peek("-") && !peek("*") && !peek("/")) return f;
      } catch (const ParseFailure&) {
      }
      pos_ = save;
      out_->nodes_.resize(nodes);
    }
    return predicate();
  }
  int settle(std::size_t at) {
    expect("(", "'(' after settle");
    skip_space();
    const std::size_t name_at = pos_;
    const std::string_view name = word();
    if (name.empty()) fail("expected a signal name");
    pos_ += name.size();
    const int sig = signal_index(name, name_at);
    const int ref = signal_index(std::string(name) + "_ref", name_at);
    expect(",", "',' after the signal");
    const double tol = number();
    expect(",", "',' after the tolerance");
    const std::size_t by_at = pos_;
    const double by = number();
    expect(")", "')' closing settle");
    if (!(tol > 0.0)) fail("the tolerance must be > 0", at);
    if (!(by >= 0.0)) fail("the settling time must be >= 0", by_at);
    // tol·|final(ref) − initial(sig)| − |sig − final(ref)| >= 0
    Node fr;
    fr.op = Op::final;
    fr.signal = ref;
    Node in;
    in.op = Op::initial;
    in.signal = sig;
    Node tol_node;
    tol_node.op = Op::constant;
    tol_node.value = tol;
    Node sg;
    sg.op = Op::signal;
    sg.signal = sig;
    const int step = binary(Op::sub, add(fr), add(in));
    Node abs_step;
    abs_step.op = Op::abs;
    abs_step.a = step;
    const int band = binary(Op::mul, add(tol_node), add(abs_step));
    Node abs_err;
    abs_err.op = Op::abs;
    abs_err.a = binary(Op::sub, add(sg), add(fr));
    Node pred;
    pred.op = Op::predicate;
    pred.ge = true;
    pred.a = band;
    pred.b = add(abs_err);
    Node inner;
    inner.op = Op::always;
    inner.a = add(pred);
    Node outer;
    outer.op = Op::eventually;
    outer.hi = by;
    outer.a = add(inner);
    return add(outer);
  }
  int predicate() {
    const int lhs = sum();
    skip_space();
    const std::size_t at = pos_;
    bool ge;
    if (accept("<=") || accept("<")) ge = false;
    else if (accept(">=") || accept(">")) ge = true;
    else fail("expected a comparison (<=, >=, <, >)", at);
    const int rhs = sum();
    Node n;
    n.op = Op::predicate;
    n.ge = ge;
    n.a = lhs;
    n.b = rhs;
    return add(n);
  }
  int sum() {
    int a = product();
    for (;;) {
      if (accept("+")) a = binary(Op::add, a, product());
      else if (accept("-")) a = binary(Op::sub, a, product());
      else return a;
    }
  }
  int product() {
    int a = atom();
    for (;;) {
      if (accept("*")) a = binary(Op::mul, a, atom());
      else if (accept("/")) a = binary(Op::div, a, atom());
      else return a;
    }
  }
  int atom() {
    skip_space();
    const std::size_t at = pos_;
    if (accept("-")) {
      Node n;
      n.op = Op::neg;
      n.a = atom();
      return add(n);
    }
    if (accept("|")) {
      Node n;
      n.op = Op::abs;
      n.a = sum();
      expect("|", "'|' closing the absolute value");
      return add(n);
    }
    if (accept("(")) {
      const int e = sum();
      expect(")", "')'");
      return e;
    }
    if (at_number()) {
      Node n;
      n.op = Op::constant;
      n.value = number();
      return add(n);
    }
    const std::string_view name = word();
    if (name.empty()) {
      if (pos_ >= text_.size()) fail("unexpected end of the formula");
      fail("expected a signal, a number, '(' or '|', found '" + std::string(1, text_[pos_]) + "'");
    }
    for (std::string_view fn : {"initial", "final"}) {
      if (name == fn) {
        pos_ += name.size();
        expect("(", "'(' after " + std::string(fn));
        skip_space();
        const std::size_t sat = pos_;
        const std::string_view s = word();
        if (s.empty()) fail("expected a signal name");
        pos_ += s.size();
        Node n;
        n.op = fn == "initial" ? Op::initial : Op::final;
        n.signal = signal_index(s, sat);
        expect(")", "')'");
        return add(n);
      }
    }
    pos_ += name.size();
    Node n;
    n.op = Op::signal;
    n.signal = signal_index(name, at);
    return add(n);
  }

  std::string_view text_;
  const std::vector<std::string>& signals_;
  Requirement* out_;
  std::size_t pos_ = 0;
};

bool Requirement::parse(std::string_view text, const std::vector<std::string>& signals, Requirement* out,
                        FormulaError* error) {
  Requirement r;
  r.text_ = std::string(text);
  try {
    FormulaParser p(text, signals, &r);
    p.parse();
  } catch (const ParseFailure& f) {
    if (error) *error = {f.column, f.message};
    return false;
  }
  *out = std::move(r);
  return true;
}

double Requirement::horizon() const {
  // The latest time a node at time 0 looks at: windows add up along a path.
  std::vector<double> reach(nodes_.size(), 0.0);
  double worst = 0.0;
  // Children always precede their parents in the pool.
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    double r = 0.0;
    if (n.a >= 0) r = std::max(r, reach[std::size_t(n.a)]);
    if (n.b >= 0) r = std::max(r, reach[std::size_t(n.b)]);
    if (n.op == Op::always || n.op == Op::eventually) r += n.hi;
    reach[i] = r;
    worst = std::max(worst, r);
  }
  return root_ >= 0 ? reach[std::size_t(root_)] : worst;
}

namespace {
// Appends (GCC 12 warns, wrongly, on chains of operator+ here: -Wrestrict).
std::string joined(std::initializer_list<std::string> parts) {
  std::string s;
  for (const std::string& p : parts) s.append(p);
  return s;
}
}  // namespace

std::string Requirement::expression_text(int id, const std::vector<std::string>& names) const {
  const Node& n = nodes_[std::size_t(id)];
  auto name = [&](int signal) {
    return signal >= 0 && std::size_t(signal) < names.size() ? names[std::size_t(signal)] : std::string("?");
  };
  auto sub = [&](int child) { return expression_text(child, names); };
  switch (n.op) {
    case Op::constant: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6g", n.value);
      return buf;
    }
    case Op::signal: return name(n.signal);
    case Op::initial: return "initial(" + name(n.signal) + ")";
    case Op::final: return "final(" + name(n.signal) + ")";
    case Op::neg: return joined({"-(", sub(n.a), ")"});
    case Op::abs: return joined({"|", sub(n.a), "|"});
    case Op::add: return joined({"(", sub(n.a), " + ", sub(n.b), ")"});
    case Op::sub: return joined({"(", sub(n.a), " - ", sub(n.b), ")"});
    case Op::mul: return joined({sub(n.a), "·", sub(n.b)});
    case Op::div: return joined({sub(n.a), "/", sub(n.b)});
    default: return "?";
  }
}

std::vector<PredicateSides> predicate_sides(const Requirement& r, const SignalTable<double>& s,
                                            const std::vector<std::string>& names) {
  std::vector<PredicateSides> out;
  const detail::Combine<double> exact;
  for (std::size_t i = 0; i < r.nodes().size(); ++i) {
    const Requirement::Node& n = r.nodes()[i];
    if (n.op != Requirement::Op::predicate) continue;
    PredicateSides p;
    p.ge = n.ge;
    p.lhs_text = r.expression_text(n.a, names);
    p.rhs_text = r.expression_text(n.b, names);
    p.lhs = detail::evaluate_node(r, n.a, s, exact);
    p.rhs = detail::evaluate_node(r, n.b, s, exact);
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace qcd
