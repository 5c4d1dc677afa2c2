#include "codegen/host_controller.hpp"

#include <dlfcn.h>

#include <cstdio>
#include <cstring>

namespace qcd::codegen {

namespace {

using StepDouble = void (*)(void*, const double*, double, const double*, double*);
using StepFloat = void (*)(void*, const float*, float, const float*, float*);

template <class F>
F symbol(void* handle, const char* name) {
  void* p = dlsym(handle, name);
  F f = nullptr;
  if (p) std::memcpy(&f, &p, sizeof f);  // object pointer to function pointer (POSIX guarantees it works)
  return f;
}

}  // namespace

HostController::HostController(const std::string& dir, bool single, const std::string& cc) : single_(single) {
  const std::string so = dir + "/libqcd_controller.so";
  const std::string cmd = cc + " -std=c99 -O2 -fPIC -shared -o " + so + " " + dir + "/qcd_controller.c -lm 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    error_ = "cannot run " + cc;
    return;
  }
  char buf[512];
  std::string out;
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  if (pclose(p) != 0) {
    error_ = cmd + ": " + out;
    return;
  }
  handle_ = dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle_) {
    error_ = dlerror();
    return;
  }
  reset_ = symbol<void (*)(void*)>(handle_, "qcd_controller_reset");
  step_ = dlsym(handle_, "qcd_controller_step");
  if (!ok()) error_ = so + ": qcd_controller_reset or qcd_controller_step missing";
  state_.assign(1 << 16, 0);  // more than any sizeof(qcd_controller) (stated in the generated header)
  if (ok()) reset();
}

HostController::~HostController() {
  if (handle_) dlclose(handle_);
}

void HostController::reset() { reset_(state_.data()); }

Vec4<double> HostController::step(const Vec12<double>& x, double omega_bar, const FlightReference<double>& r) {
  const double ref[12] = {r.pos(0), r.pos(1), r.pos(2), r.vel(0), r.vel(1), r.vel(2),
                          r.acc(0), r.acc(1), r.acc(2), r.psi,    r.psi_dot, r.psi_ddot};
  Vec4<double> u;
  if (single_) {
    float xf[12], rf[12], uf[4];
    for (int i = 0; i < 12; ++i) {
      xf[i] = float(x(i));
      rf[i] = float(ref[i]);
    }
    StepFloat f = nullptr;
    std::memcpy(&f, &step_, sizeof f);
    f(state_.data(), xf, float(omega_bar), rf, uf);
    for (int i = 0; i < 4; ++i) u(i) = uf[i];
  } else {
    double ud[4];
    StepDouble f = nullptr;
    std::memcpy(&f, &step_, sizeof f);
    f(state_.data(), x.data(), omega_bar, ref, ud);
    for (int i = 0; i < 4; ++i) u(i) = ud[i];
  }
  return u;
}

}  // namespace qcd::codegen
