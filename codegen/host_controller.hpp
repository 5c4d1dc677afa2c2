#pragma once
/// An exported controller (export_c) compiled on the host and called through
/// its C ABI: to fly the flight code around qcd's plant (closed-loop checks,
/// benchmarks). The generated qcd_controller.c is compiled into a shared
/// object with the host's C compiler and loaded with dlopen.
#include <string>
#include <vector>

#include "core/controllers/flight_controller.hpp"

namespace qcd::codegen {

class HostController {
 public:
  /// Compiles DIR/qcd_controller.c with `cc` (-std=c99 -O2 -fPIC -shared) and
  /// loads it; `single`: the export is single precision. ok() false with
  /// error() set when that fails.
  HostController(const std::string& dir, bool single, const std::string& cc = "cc");
  ~HostController();
  HostController(const HostController&) = delete;
  HostController& operator=(const HostController&) = delete;

  bool ok() const { return reset_ != nullptr && step_ != nullptr; }
  const std::string& error() const { return error_; }
  void reset();
  /// u = qcd_controller_step(x, Ω̄, ref), converted to and from the export's precision.
  Vec4<double> step(const Vec12<double>& x, double omega_bar, const FlightReference<double>& r);

 private:
  bool single_;
  std::string error_;
  void* handle_ = nullptr;
  void (*reset_)(void*) = nullptr;
  void* step_ = nullptr;
  std::vector<unsigned char> state_;
};

}  // namespace qcd::codegen
