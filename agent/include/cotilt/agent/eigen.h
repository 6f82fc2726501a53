#pragma once
// Eigen, included once for the whole module. GCC 12 reports false
// -Wmaybe-uninitialized warnings inside Eigen 3.4's AVX-512 kernels (the
// intrinsics' deliberately undefined registers); they are silenced for
// Eigen's code only.

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Core>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
