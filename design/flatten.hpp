#pragma once
/// QCD_FLATTEN: [[gnu::flatten]] for the few functions that run a whole
/// simulation in ceres::Jet arithmetic. Inlining everything they call lets GCC
/// keep the Jets' lanes in registers across the small Eigen kernels instead
/// of calling each out of line (measured in identify: 27.3 s → 16.0 s CPU).
/// Not under the sanitizers: an instrumented flattened body takes GCC over
/// 20 minutes and several GB to compile, and those builds are not for speed.
#if defined(__SANITIZE_ADDRESS__)
#define QCD_FLATTEN
#else
#define QCD_FLATTEN [[gnu::flatten]]
#endif
