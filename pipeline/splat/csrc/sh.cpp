// View-dependent colours from real spherical harmonics of degree 1 to 3 on the CPU, forward and analytic backward,
// fused per Gaussian. The semantics are pipeline/splat/sh.py's sh_colors: the direction is the unit vector from
// each camera centre to the mean (its length clamped at 1e-12, as torch's normalize), the basis is INRIA's eval_sh
// ordering and signs, and colour = max(0, sum_k basis_k sh_k + 0.5). The backward pass returns the gradients of
// the coefficients and the means (the cameras get none), summed over cameras per Gaussian: one thread writes each
// Gaussian, so the sums are deterministic.
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/core/Tensor.h>
#include <ATen/ops/empty.h>
#include <ATen/ops/zeros_like.h>
#include <torch/library.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <tuple>

namespace {

// The same values as pipeline/splat/sh.py (a test compares the results).
constexpr double C0 = 0.28209479177387814, C1 = 0.4886025119029199;
constexpr double C2[5] = {1.0925484305920792, -1.0925484305920792, 0.31539156525252005, -1.0925484305920792,
                          0.5462742152960396};
constexpr double C3[7] = {-0.5900435899266435, 2.890611442640554, -0.4570457994644658, 0.3731763325901154,
                          -0.4570457994644658, 1.445305721320277, -0.5900435899266435};
constexpr double NORM_EPS = 1e-12;
constexpr int64_t K_MAX = 16;

// The unit direction from a camera centre to a mean, and the length it was divided by.
template <typename T>
struct Direction {
  T v[3], d[3], length;
  bool clamped;
};

template <typename T>
Direction<T> direction(const T* mean, const T* centre) {
  Direction<T> r;
  for (int i = 0; i < 3; ++i) r.v[i] = mean[i] - centre[i];
  const T norm = std::sqrt(r.v[0] * r.v[0] + r.v[1] * r.v[1] + r.v[2] * r.v[2]);
  r.clamped = !(norm >= T(NORM_EPS));
  r.length = r.clamped ? T(NORM_EPS) : norm;
  for (int i = 0; i < 3; ++i) r.d[i] = r.v[i] / r.length;
  return r;
}

// The basis [K] at unit direction (x, y, z), degree 1 to 3.
template <typename T>
void basis(T x, T y, T z, int64_t degree, T* b) {
  b[0] = T(C0);
  b[1] = T(-C1) * y, b[2] = T(C1) * z, b[3] = T(-C1) * x;
  if (degree < 2) return;
  const T xx = x * x, yy = y * y, zz = z * z;
  b[4] = T(C2[0]) * x * y, b[5] = T(C2[1]) * y * z, b[6] = T(C2[2]) * (2 * zz - xx - yy);
  b[7] = T(C2[3]) * x * z, b[8] = T(C2[4]) * (xx - yy);
  if (degree < 3) return;
  b[9] = T(C3[0]) * y * (3 * xx - yy), b[10] = T(C3[1]) * x * y * z, b[11] = T(C3[2]) * y * (4 * zz - xx - yy);
  b[12] = T(C3[3]) * z * (2 * zz - 3 * xx - 3 * yy), b[13] = T(C3[4]) * x * (4 * zz - xx - yy);
  b[14] = T(C3[5]) * z * (xx - yy), b[15] = T(C3[6]) * x * (xx - 3 * yy);
}

// The gradient of the direction (x, y, z) from the basis's gradient vb [K].
template <typename T>
void basis_vjp(T x, T y, T z, int64_t degree, const T* vb, T* vd) {
  vd[0] = T(-C1) * vb[3], vd[1] = T(-C1) * vb[1], vd[2] = T(C1) * vb[2];
  if (degree < 2) return;
  const T xx = x * x, yy = y * y, zz = z * z;
  vd[0] += T(C2[0]) * y * vb[4] - T(C2[2]) * 2 * x * vb[6] + T(C2[3]) * z * vb[7] + T(C2[4]) * 2 * x * vb[8];
  vd[1] += T(C2[0]) * x * vb[4] + T(C2[1]) * z * vb[5] - T(C2[2]) * 2 * y * vb[6] - T(C2[4]) * 2 * y * vb[8];
  vd[2] += T(C2[1]) * y * vb[5] + T(C2[2]) * 4 * z * vb[6] + T(C2[3]) * x * vb[7];
  if (degree < 3) return;
  vd[0] += T(C3[0]) * 6 * x * y * vb[9] + T(C3[1]) * y * z * vb[10] - T(C3[2]) * 2 * x * y * vb[11] -
           T(C3[3]) * 6 * x * z * vb[12] + T(C3[4]) * (4 * zz - 3 * xx - yy) * vb[13] +
           T(C3[5]) * 2 * x * z * vb[14] + T(C3[6]) * 3 * (xx - yy) * vb[15];
  vd[1] += T(C3[0]) * 3 * (xx - yy) * vb[9] + T(C3[1]) * x * z * vb[10] + T(C3[2]) * (4 * zz - xx - 3 * yy) * vb[11] -
           T(C3[3]) * 6 * y * z * vb[12] - T(C3[4]) * 2 * x * y * vb[13] - T(C3[5]) * 2 * y * z * vb[14] -
           T(C3[6]) * 6 * x * y * vb[15];
  vd[2] += T(C3[1]) * x * y * vb[10] + T(C3[2]) * 8 * y * z * vb[11] + T(C3[3]) * (6 * zz - 3 * xx - 3 * yy) * vb[12] +
           T(C3[4]) * 8 * x * z * vb[13] + T(C3[5]) * (xx - yy) * vb[14];
}

int64_t degree_of(int64_t K) {
  const int64_t degree = K == 4 ? 1 : K == 9 ? 2 : K == 16 ? 3 : -1;
  TORCH_CHECK(degree > 0, "sh must be [N, K, 3] with K in 4, 9, 16");
  return degree;
}

void check_inputs(const at::Tensor& sh, const at::Tensor& means, const at::Tensor& centres) {
  TORCH_CHECK(sh.dim() == 3 && sh.size(2) == 3, "sh must be [N, K, 3]");
  TORCH_CHECK(means.dim() == 2 && means.size(0) == sh.size(0) && means.size(1) == 3, "means must be [N, 3]");
  TORCH_CHECK(centres.dim() == 2 && centres.size(1) == 3, "centres must be [C, 3]");
  for (const auto* t : {&sh, &means, &centres}) {
    TORCH_CHECK(t->device().is_cpu() && t->is_contiguous(), "inputs must be contiguous CPU tensors");
    TORCH_CHECK(t->scalar_type() == sh.scalar_type(), "inputs must share one floating dtype");
  }
}

// Colours [C, N, 3] of coefficients sh [N, K, 3] at means [N, 3] seen from camera centres [C, 3].
at::Tensor sh_fwd(const at::Tensor& sh, const at::Tensor& means, const at::Tensor& centres) {
  check_inputs(sh, means, centres);
  const int64_t N = sh.size(0), K = sh.size(1), C = centres.size(0), degree = degree_of(K);
  at::Tensor colors = at::empty({C, N, 3}, sh.options());
  AT_DISPATCH_FLOATING_TYPES(sh.scalar_type(), "sh_fwd", [&] {
    using T = scalar_t;
    const T *coef = sh.data_ptr<T>(), *mu = means.data_ptr<T>(), *cen = centres.data_ptr<T>();
    T* out = colors.data_ptr<T>();
    at::parallel_for(0, N, 256, [&](int64_t n0, int64_t n1) {
      T b[K_MAX];
      for (int64_t n = n0; n < n1; ++n) {
        for (int64_t c = 0; c < C; ++c) {
          const Direction<T> dir = direction<T>(mu + 3 * n, cen + 3 * c);
          basis<T>(dir.d[0], dir.d[1], dir.d[2], degree, b);
          for (int64_t e = 0; e < 3; ++e) {
            T acc = 0;
            for (int64_t k = 0; k < K; ++k) acc += b[k] * coef[(n * K + k) * 3 + e];
            out[(c * N + n) * 3 + e] = std::max(acc + T(0.5), T(0));
          }
        }
      }
    });
  });
  return colors;
}

// Gradients of sh [N, K, 3] and means [N, 3] from the colours' gradient v_colors [C, N, 3].
std::tuple<at::Tensor, at::Tensor> sh_bwd(const at::Tensor& sh, const at::Tensor& means, const at::Tensor& centres,
                                          const at::Tensor& v_colors) {
  check_inputs(sh, means, centres);
  const int64_t N = sh.size(0), K = sh.size(1), C = centres.size(0), degree = degree_of(K);
  TORCH_CHECK(v_colors.sizes() == at::IntArrayRef({C, N, 3}), "v_colors must be [C, N, 3]");
  const at::Tensor grad = v_colors.contiguous().to(sh.scalar_type());
  at::Tensor v_sh = at::zeros_like(sh), v_means = at::zeros_like(means);
  AT_DISPATCH_FLOATING_TYPES(sh.scalar_type(), "sh_bwd", [&] {
    using T = scalar_t;
    const T *coef = sh.data_ptr<T>(), *mu = means.data_ptr<T>(), *cen = centres.data_ptr<T>();
    const T* g = grad.data_ptr<T>();
    T *vs = v_sh.data_ptr<T>(), *vm = v_means.data_ptr<T>();
    at::parallel_for(0, N, 256, [&](int64_t n0, int64_t n1) {
      T b[K_MAX], vb[K_MAX];
      for (int64_t n = n0; n < n1; ++n) {
        const T* s = coef + n * K * 3;
        for (int64_t c = 0; c < C; ++c) {
          const T* gc = g + (c * N + n) * 3;
          if (gc[0] == 0 && gc[1] == 0 && gc[2] == 0) continue;
          const Direction<T> dir = direction<T>(mu + 3 * n, cen + 3 * c);
          basis<T>(dir.d[0], dir.d[1], dir.d[2], degree, b);
          T gm[3];
          for (int64_t e = 0; e < 3; ++e) {  // clamp_min's gradient passes where its input is >= 0
            T acc = 0;
            for (int64_t k = 0; k < K; ++k) acc += b[k] * s[k * 3 + e];
            gm[e] = acc + T(0.5) >= 0 ? gc[e] : T(0);
          }
          for (int64_t k = 0; k < K; ++k) {
            vb[k] = s[k * 3] * gm[0] + s[k * 3 + 1] * gm[1] + s[k * 3 + 2] * gm[2];
            for (int64_t e = 0; e < 3; ++e) vs[(n * K + k) * 3 + e] += b[k] * gm[e];
          }
          T vd[3];
          basis_vjp<T>(dir.d[0], dir.d[1], dir.d[2], degree, vb, vd);
          const T dot = dir.clamped ? T(0) : dir.d[0] * vd[0] + dir.d[1] * vd[1] + dir.d[2] * vd[2];
          for (int i = 0; i < 3; ++i) vm[3 * n + i] += (vd[i] - dir.d[i] * dot) / dir.length;
        }
      }
    });
  });
  return {v_sh, v_means};
}

}  // namespace

TORCH_LIBRARY_FRAGMENT(grasplat_splat, m) {
  m.def("sh_fwd(Tensor sh, Tensor means, Tensor centres) -> Tensor");
  m.def("sh_bwd(Tensor sh, Tensor means, Tensor centres, Tensor v_colors) -> (Tensor, Tensor)");
}

TORCH_LIBRARY_IMPL(grasplat_splat, CPU, m) {
  m.impl("sh_fwd", &sh_fwd);
  m.impl("sh_bwd", &sh_bwd);
}
