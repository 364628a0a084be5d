// EWA projection of 3D Gaussians into pinhole cameras on the CPU, forward and analytic backward, fused per
// Gaussian. The semantics are pipeline/splat/brute.py's project (gsplat 1.5.3's): rotation from the normalised
// quaternion (w, x, y, z), covariance R S S R^T with S = exp(log_scales), the Jacobian's view-space x/y clamped
// 30% beyond the image edges, eps2d added to the 2D covariance, Gaussians nearer than near_plane invalid (their
// depth replaced by 1 inside the Jacobian). The backward pass returns the gradients of the means, quaternions and
// log-scales (the cameras get none), summed over cameras per Gaussian: one thread writes each Gaussian.
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/core/Tensor.h>
#include <ATen/ops/empty.h>
#include <ATen/ops/zeros_like.h>
#include <torch/library.h>

#include <cmath>
#include <cstdint>
#include <tuple>
#include <vector>

namespace {

constexpr double FOV_CLAMP = 0.3;  // pipeline/splat/constants.py: the Jacobian's clamp beyond the image edges

template <typename T>
struct Camera {
  T R[3][3], t[3], fx, fy, cx, cy, lo_x, hi_x, lo_y, hi_y;
};

template <typename T>
Camera<T> camera(const T* view, const T* K, int64_t width, int64_t height) {  // view [4, 4], K [3, 3]
  Camera<T> c;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c.R[i][j] = view[4 * i + j];
    c.t[i] = view[4 * i + 3];
  }
  c.fx = K[0], c.cx = K[2], c.fy = K[4], c.cy = K[5];
  const T tan_x = T(0.5) * T(width) / c.fx, tan_y = T(0.5) * T(height) / c.fy;
  c.lo_x = -(c.cx / c.fx + T(FOV_CLAMP) * tan_x), c.hi_x = (T(width) - c.cx) / c.fx + T(FOV_CLAMP) * tan_x;
  c.lo_y = -(c.cy / c.fy + T(FOV_CLAMP) * tan_y), c.hi_y = (T(height) - c.cy) / c.fy + T(FOV_CLAMP) * tan_y;
  return c;
}

// The Gaussian's rotation R, scaled axes M = R diag(s) and covariance Sigma = M M^T in world space.
template <typename T>
struct Shape {
  T q[4], qnorm, R[3][3], s[3], M[3][3], S[3][3];
};

template <typename T>
Shape<T> shape(const T* quat, const T* log_scale) {
  Shape<T> g;
  g.qnorm = std::sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]);
  for (int i = 0; i < 4; ++i) g.q[i] = quat[i] / g.qnorm;
  const T w = g.q[0], x = g.q[1], y = g.q[2], z = g.q[3];
  const T R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                     {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                     {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  for (int j = 0; j < 3; ++j) g.s[j] = std::exp(log_scale[j]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) g.R[i][j] = R[i][j], g.M[i][j] = R[i][j] * g.s[j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) g.S[i][j] = g.M[i][0] * g.M[j][0] + g.M[i][1] * g.M[j][1] + g.M[i][2] * g.M[j][2];
  return g;
}

// One Gaussian seen by one camera: view-space centre, Jacobian, view-space and screen covariances.
template <typename T>
struct View {
  T p[3], z, u_x, u_y, tx, ty, J[2][3], Sc[3][3], a, b, c, det;
  bool front, in_x, in_y;
};

template <typename T>
View<T> view_of(const Camera<T>& cam, const T* mean, const Shape<T>& g, T eps2d, T near_plane) {
  View<T> v;
  for (int i = 0; i < 3; ++i)
    v.p[i] = cam.R[i][0] * mean[0] + cam.R[i][1] * mean[1] + cam.R[i][2] * mean[2] + cam.t[i];
  v.front = v.p[2] > near_plane;
  v.z = v.front ? v.p[2] : T(1);
  v.u_x = v.p[0] / v.z, v.u_y = v.p[1] / v.z;
  v.in_x = v.u_x >= cam.lo_x && v.u_x <= cam.hi_x, v.in_y = v.u_y >= cam.lo_y && v.u_y <= cam.hi_y;
  v.tx = v.z * std::min(std::max(v.u_x, cam.lo_x), cam.hi_x);
  v.ty = v.z * std::min(std::max(v.u_y, cam.lo_y), cam.hi_y);
  const T J[2][3] = {{cam.fx / v.z, 0, -cam.fx * v.tx / (v.z * v.z)}, {0, cam.fy / v.z, -cam.fy * v.ty / (v.z * v.z)}};
  T RS[3][3];  // R_cam Sigma
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) RS[i][j] = cam.R[i][0] * g.S[0][j] + cam.R[i][1] * g.S[1][j] + cam.R[i][2] * g.S[2][j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      v.Sc[i][j] = RS[i][0] * cam.R[j][0] + RS[i][1] * cam.R[j][1] + RS[i][2] * cam.R[j][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) v.J[i][j] = J[i][j];
  T JS[2][3];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) JS[i][j] = J[i][0] * v.Sc[0][j] + J[i][1] * v.Sc[1][j] + J[i][2] * v.Sc[2][j];
  v.a = JS[0][0] * J[0][0] + JS[0][1] * J[0][1] + JS[0][2] * J[0][2] + eps2d;
  v.b = JS[0][0] * J[1][0] + JS[0][1] * J[1][1] + JS[0][2] * J[1][2];
  v.c = JS[1][0] * J[1][0] + JS[1][1] * J[1][1] + JS[1][2] * J[1][2] + eps2d;
  v.det = v.a * v.c - v.b * v.b;
  return v;
}

// Every camera's rotation, translation, intrinsics and clamp limits, built once per call.
template <typename T>
std::vector<Camera<T>> cameras(const at::Tensor& viewmats, const at::Tensor& Ks, int64_t width, int64_t height) {
  std::vector<Camera<T>> out;
  for (int64_t c = 0; c < viewmats.size(0); ++c)
    out.push_back(camera<T>(viewmats.data_ptr<T>() + 16 * c, Ks.data_ptr<T>() + 9 * c, width, height));
  return out;
}

void check_inputs(const at::Tensor& means, const at::Tensor& quats, const at::Tensor& log_scales,
                  const at::Tensor& viewmats, const at::Tensor& Ks) {
  TORCH_CHECK(means.dim() == 2 && means.size(1) == 3, "means must be [N, 3]");
  const auto N = means.size(0), C = viewmats.size(0);
  TORCH_CHECK(quats.sizes() == at::IntArrayRef({N, 4}), "quats must be [N, 4]");
  TORCH_CHECK(log_scales.sizes() == at::IntArrayRef({N, 3}), "log_scales must be [N, 3]");
  TORCH_CHECK(viewmats.sizes() == at::IntArrayRef({C, 4, 4}), "viewmats must be [C, 4, 4]");
  TORCH_CHECK(Ks.sizes() == at::IntArrayRef({C, 3, 3}), "Ks must be [C, 3, 3]");
  for (const auto* t : {&means, &quats, &log_scales, &viewmats, &Ks}) {
    TORCH_CHECK(t->device().is_cpu() && t->is_contiguous(), "inputs must be contiguous CPU tensors");
    TORCH_CHECK(t->scalar_type() == means.scalar_type(), "inputs must share one floating dtype");
  }
}

std::tuple<at::Tensor, at::Tensor, at::Tensor, at::Tensor> project_fwd(
    const at::Tensor& means, const at::Tensor& quats, const at::Tensor& log_scales, const at::Tensor& viewmats,
    const at::Tensor& Ks, int64_t width, int64_t height, double eps2d, double near_plane) {
  check_inputs(means, quats, log_scales, viewmats, Ks);
  const int64_t N = means.size(0), C = viewmats.size(0);
  at::Tensor means2d = at::empty({C, N, 2}, means.options()), conics = at::empty({C, N, 3}, means.options());
  at::Tensor depths = at::empty({C, N}, means.options()), valid = at::empty({C, N}, means.options().dtype(at::kBool));
  AT_DISPATCH_FLOATING_TYPES(means.scalar_type(), "project_fwd", [&] {
    using T = scalar_t;
    const T *mu = means.data_ptr<T>(), *q = quats.data_ptr<T>(), *ls = log_scales.data_ptr<T>();
    T *m2 = means2d.data_ptr<T>(), *con = conics.data_ptr<T>(), *dep = depths.data_ptr<T>();
    bool* ok = valid.data_ptr<bool>();
    const std::vector<Camera<T>> cams = cameras<T>(viewmats, Ks, width, height);
    at::parallel_for(0, N, 256, [&](int64_t n0, int64_t n1) {
      for (int64_t n = n0; n < n1; ++n) {
        const Shape<T> g = shape<T>(q + 4 * n, ls + 3 * n);
        for (int64_t c = 0; c < C; ++c) {
          const Camera<T>& cam = cams[c];
          const View<T> v = view_of<T>(cam, mu + 3 * n, g, T(eps2d), T(near_plane));
          const int64_t k = c * N + n;
          m2[2 * k] = cam.fx * v.p[0] / v.z + cam.cx, m2[2 * k + 1] = cam.fy * v.p[1] / v.z + cam.cy;
          con[3 * k] = v.c / v.det, con[3 * k + 1] = -v.b / v.det, con[3 * k + 2] = v.a / v.det;
          dep[k] = v.p[2];
          ok[k] = v.front && v.det > 0;
        }
      }
    });
  });
  return {means2d, conics, depths, valid};
}

// Gradient of the screen covariance's (a, b, c) from the conic's (c, -b, a) / det.
template <typename T>
void conic_vjp(const View<T>& v, const T* vcon, T& va, T& vb, T& vc) {
  const T d = v.det, d2 = d * d, A = vcon[0], B = vcon[1], C = vcon[2];
  va = -A * v.c * v.c / d2 + B * v.b * v.c / d2 + C * (1 / d - v.a * v.c / d2);
  vb = 2 * A * v.b * v.c / d2 + B * (-1 / d - 2 * v.b * v.b / d2) + 2 * C * v.a * v.b / d2;
  vc = A * (1 / d - v.a * v.c / d2) + B * v.a * v.b / d2 - C * v.a * v.a / d2;
}

// One camera's contribution: adds to the mean's gradient vmu [3] and to Sigma's gradient vS [3][3].
template <typename T>
void view_vjp(const Camera<T>& cam, const View<T>& v, const T* vm2, const T* vcon, T vdepth, T* vmu, T vS[3][3]) {
  T va, vb, vc;
  conic_vjp(v, vcon, va, vb, vc);
  const T V[2][2] = {{va, vb}, {0, vc}};  // only cov2d[0][1] is read for b
  T VJ[2][3] = {}, VSc[3][3];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 2; ++k)
        for (int l = 0; l < 3; ++l) VJ[i][j] += (V[i][k] + V[k][i]) * v.J[k][l] * v.Sc[l][j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      VSc[i][j] = 0;
      for (int k = 0; k < 2; ++k)
        for (int l = 0; l < 2; ++l) VSc[i][j] += v.J[k][i] * V[k][l] * v.J[l][j];
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) vS[i][j] += cam.R[k][i] * VSc[k][l] * cam.R[l][j];
  const T z = v.z, z2 = z * z, z3 = z2 * z;
  const T vtx = -VJ[0][2] * cam.fx / z2, vty = -VJ[1][2] * cam.fy / z2;
  T vp[3] = {vm2[0] * cam.fx / z, vm2[1] * cam.fy / z, vdepth};
  T vz = -VJ[0][0] * cam.fx / z2 + 2 * VJ[0][2] * cam.fx * v.tx / z3 - VJ[1][1] * cam.fy / z2 +
         2 * VJ[1][2] * cam.fy * v.ty / z3 - (vm2[0] * cam.fx * v.p[0] + vm2[1] * cam.fy * v.p[1]) / z2;
  if (v.in_x) vp[0] += vtx; else vz += vtx * v.tx / z;
  if (v.in_y) vp[1] += vty; else vz += vty * v.ty / z;
  if (v.front) vp[2] += vz;
  for (int j = 0; j < 3; ++j) vmu[j] += cam.R[0][j] * vp[0] + cam.R[1][j] * vp[1] + cam.R[2][j] * vp[2];
}

// Gradients of the quaternion [4] and log-scales [3] from Sigma's gradient vS.
template <typename T>
void shape_vjp(const Shape<T>& g, const T vS[3][3], T* vq, T* vls) {
  T VM[3][3], VR[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      VM[i][j] = 0;
      for (int k = 0; k < 3; ++k) VM[i][j] += (vS[i][k] + vS[k][i]) * g.M[k][j];
    }
  for (int j = 0; j < 3; ++j) {
    T vs = 0;
    for (int i = 0; i < 3; ++i) VR[i][j] = VM[i][j] * g.s[j], vs += VM[i][j] * g.R[i][j];
    vls[j] += vs * g.s[j];
  }
  const T w = g.q[0], x = g.q[1], y = g.q[2], z = g.q[3];
  const T vn[4] = {
      2 * (-z * VR[0][1] + y * VR[0][2] + z * VR[1][0] - x * VR[1][2] - y * VR[2][0] + x * VR[2][1]),
      2 * (y * VR[0][1] + z * VR[0][2] + y * VR[1][0] - 2 * x * VR[1][1] - w * VR[1][2] + z * VR[2][0] +
           w * VR[2][1] - 2 * x * VR[2][2]),
      2 * (-2 * y * VR[0][0] + x * VR[0][1] + w * VR[0][2] + x * VR[1][0] + z * VR[1][2] - w * VR[2][0] +
           z * VR[2][1] - 2 * y * VR[2][2]),
      2 * (-2 * z * VR[0][0] - w * VR[0][1] + x * VR[0][2] + w * VR[1][0] - 2 * z * VR[1][1] + y * VR[1][2] +
           x * VR[2][0] + y * VR[2][1])};
  const T dot = vn[0] * g.q[0] + vn[1] * g.q[1] + vn[2] * g.q[2] + vn[3] * g.q[3];
  for (int i = 0; i < 4; ++i) vq[i] += (vn[i] - g.q[i] * dot) / g.qnorm;
}

std::tuple<at::Tensor, at::Tensor, at::Tensor> project_bwd(
    const at::Tensor& means, const at::Tensor& quats, const at::Tensor& log_scales, const at::Tensor& viewmats,
    const at::Tensor& Ks, int64_t width, int64_t height, double eps2d, double near_plane, const at::Tensor& v_means2d,
    const at::Tensor& v_conics, const at::Tensor& v_depths) {
  check_inputs(means, quats, log_scales, viewmats, Ks);
  const int64_t N = means.size(0), C = viewmats.size(0);
  const at::Tensor vm2 = v_means2d.contiguous(), vcon = v_conics.contiguous(), vdep = v_depths.contiguous();
  at::Tensor v_means = at::zeros_like(means), v_quats = at::zeros_like(quats), v_ls = at::zeros_like(log_scales);
  AT_DISPATCH_FLOATING_TYPES(means.scalar_type(), "project_bwd", [&] {
    using T = scalar_t;
    const T *mu = means.data_ptr<T>(), *q = quats.data_ptr<T>(), *ls = log_scales.data_ptr<T>();
    const T *gm2 = vm2.data_ptr<T>(), *gcon = vcon.data_ptr<T>(), *gdep = vdep.data_ptr<T>();
    T *vmu = v_means.data_ptr<T>(), *vq = v_quats.data_ptr<T>(), *vls = v_ls.data_ptr<T>();
    const std::vector<Camera<T>> cams = cameras<T>(viewmats, Ks, width, height);
    at::parallel_for(0, N, 256, [&](int64_t n0, int64_t n1) {
      for (int64_t n = n0; n < n1; ++n) {
        const Shape<T> g = shape<T>(q + 4 * n, ls + 3 * n);
        T vS[3][3] = {};
        bool any = false;
        for (int64_t c = 0; c < C; ++c) {
          const int64_t k = c * N + n;
          const T* m = gm2 + 2 * k;
          const T* con = gcon + 3 * k;
          if (m[0] == 0 && m[1] == 0 && con[0] == 0 && con[1] == 0 && con[2] == 0 && gdep[k] == 0) continue;
          view_vjp<T>(cams[c], view_of<T>(cams[c], mu + 3 * n, g, T(eps2d), T(near_plane)), m, con, gdep[k],
                      vmu + 3 * n, vS);
          any = true;
        }
        if (any) shape_vjp<T>(g, vS, vq + 4 * n, vls + 3 * n);
      }
    });
  });
  return {v_means, v_quats, v_ls};
}

}  // namespace

TORCH_LIBRARY_FRAGMENT(grasplat_splat, m) {
  m.def("project_fwd(Tensor means, Tensor quats, Tensor log_scales, Tensor viewmats, Tensor Ks, int width, "
        "int height, float eps2d, float near_plane) -> (Tensor, Tensor, Tensor, Tensor)");
  m.def("project_bwd(Tensor means, Tensor quats, Tensor log_scales, Tensor viewmats, Tensor Ks, int width, "
        "int height, float eps2d, float near_plane, Tensor v_means2d, Tensor v_conics, Tensor v_depths) "
        "-> (Tensor, Tensor, Tensor)");
}

TORCH_LIBRARY_IMPL(grasplat_splat, CPU, m) {
  m.impl("project_fwd", &project_fwd);
  m.impl("project_bwd", &project_bwd);
}
