#pragma once
/// One fractional operator of SPEC §6 applied to a uniformly sampled signal:
/// what `qcd fracop` computes (app/fracop_command.cpp) and qcd.fracop returns.
#include <string>
#include <vector>

namespace qcd::app {

/// f sampled at t = 0, dt, 2dt, … → the operator's value at each sample.
/// kind "rl" or "caputo"; method gl, gl_short, oustaloup, oustaloup_refined
/// or soe; order < 0 is the integral of order −order. InputError names the
/// argument (`prefix` + "order", …) that is out of range.
std::vector<double> apply_fracop(const std::vector<double>& f, double order, const std::string& kind,
                                 const std::string& method, double dt, double tol, const std::string& prefix = "--");

}  // namespace qcd::app
