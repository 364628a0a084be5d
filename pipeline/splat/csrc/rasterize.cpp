// Tile-based 3DGS compositing on the CPU with gsplat 1.5.3's semantics: forward and analytic backward.
//
// Inputs are projected Gaussians per camera (screen means, conics, per-camera features, opacities,
// depths and screen radii, radius 0 meaning culled). Each Gaussian is binned into the 16 x 16 tiles
// its radius touches; each tile's list is sorted front to back by depth; pixels composite their
// tile's list with alpha = min(0.999, o exp(-sigma)), skip alpha < 1/255 and stop before the
// transmittance would reach 1e-4. The forward pass takes a tile row's 16 pixels together (struct Row)
// with each pixel's arithmetic unchanged, and evaluates a Gaussian only at the rows and pixels its
// alpha can reach 1/255 in (culled from its conic, conservatively, so the skipped pairs are exactly
// those the loop would skip). When gradients are wanted it records each composited (pixel, Gaussian)
// pair with its exp(-sigma); the backward pass walks those records back to front instead of searching
// the lists again, recovering the transmittance by division as gsplat does. Gradients are written per
// tile and Gaussian (no races, deterministic) and summed per Gaussian afterwards.
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <ATen/core/Tensor.h>
#include <ATen/ops/empty.h>
#include <ATen/ops/zeros.h>
#include <ATen/ops/zeros_like.h>
#include <torch/library.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <tuple>
#include <vector>

namespace {

// The same values as pipeline/splat/constants.py (a test compares them).
constexpr int64_t TILE = 16;
constexpr double ALPHA_MIN = 1.0 / 255.0;
constexpr double ALPHA_MAX = 0.999;
constexpr double T_MIN = 1e-4;

struct Grid {
  int64_t cams, tiles_x, tiles_y;
  int64_t tiles() const { return tiles_x * tiles_y; }
};

// The tiles [lo, hi) that a Gaussian at centre +- r touches along one axis, as gsplat's isect_tiles.
inline std::pair<int64_t, int64_t> tile_span(double centre, double r, int64_t tiles) {
  const double lo = std::floor((centre - r) / TILE), hi = std::ceil((centre + r) / TILE);
  if (!(lo < hi)) return {0, 0};  // also catches NaN
  return {(int64_t)std::clamp(lo, 0.0, (double)tiles), (int64_t)std::clamp(hi, 0.0, (double)tiles)};
}

// Per-(camera, tile) offsets [C * tiles + 1] and Gaussian ids sorted by depth within each tile;
// radii [C, N, 2] are gsplat's per-axis pixel radii, 0 for culled Gaussians.
template <typename T>
std::tuple<at::Tensor, at::Tensor> bin(const at::Tensor& means2d, const at::Tensor& radii, const at::Tensor& depths,
                                       const Grid& g) {
  const int64_t N = means2d.size(1);
  auto m = means2d.accessor<T, 3>();
  auto rad = radii.accessor<T, 3>();
  auto dep = depths.accessor<T, 2>();
  std::vector<std::vector<int32_t>> lists(g.cams * g.tiles());
  at::parallel_for(0, g.cams, 1, [&](int64_t c0, int64_t c1) {
    for (int64_t c = c0; c < c1; ++c) {
      for (int64_t n = 0; n < N; ++n) {
        const T rx = rad[c][n][0], ry = rad[c][n][1];
        if (!(rx > 0 && ry > 0)) continue;
        auto [tx0, tx1] = tile_span(m[c][n][0], rx, g.tiles_x);
        auto [ty0, ty1] = tile_span(m[c][n][1], ry, g.tiles_y);
        for (int64_t ty = ty0; ty < ty1; ++ty)
          for (int64_t tx = tx0; tx < tx1; ++tx) lists[c * g.tiles() + ty * g.tiles_x + tx].push_back((int32_t)n);
      }
    }
  });
  at::Tensor offsets = at::empty({g.cams * g.tiles() + 1}, at::kLong);
  auto off = offsets.accessor<int64_t, 1>();
  off[0] = 0;
  for (size_t i = 0; i < lists.size(); ++i) off[i + 1] = off[i] + (int64_t)lists[i].size();
  at::Tensor ids = at::empty({off[lists.size()]}, at::kInt);
  int32_t* id_ptr = ids.data_ptr<int32_t>();
  at::parallel_for(0, (int64_t)lists.size(), 1, [&](int64_t i0, int64_t i1) {
    std::vector<std::pair<T, int32_t>> keyed;  // (depth, id): ties stay in id order, as a stable sort keeps them
    for (int64_t i = i0; i < i1; ++i) {
      const int64_t c = i / g.tiles();
      keyed.clear();
      for (const int32_t n : lists[i]) keyed.emplace_back(dep[c][n], n);
      std::sort(keyed.begin(), keyed.end());
      for (size_t k = 0; k < keyed.size(); ++k) id_ptr[off[i] + k] = keyed[k].second;
    }
  });
  return {offsets, ids};
}

// One tile's Gaussians gathered contiguously: x, y, conic a, b, c, opacity, the largest sigma whose alpha can
// reach 1/255 (ln(255 o), padded so rounding never skips a kept pair), then the culling terms (below), then D
// features.
constexpr int64_t HEAD = 12;

// Where a Gaussian can reach: sigma = a dx^2 / 2 + b dx dy + c dy^2 / 2 stays under the threshold s inside an
// ellipse, whose rows span |dy| <= sqrt(2 s a / det) and whose row at dy spans dx in -b dy / a +- sqrt(2 s a - det
// dy^2) / a (det = a c - b^2). The bounds use s widened by CULL_SLACK and CULL_PAD and are then widened by
// CULL_MARGIN pixels, so every pixel left out has a sigma that the compositing loop, in its own precision, also
// finds above the threshold: culling only skips pairs that loop would skip, and the images and gradients stay the
// same to the bit. A nearly degenerate conic (det tiny against a c, where that rounding argument fails) or a
// non-finite one is not culled. 1 / a and b / a are kept in the buffer's precision, so a row's span is widened by
// CULL_REL of its extent as well, more than their rounding can move it.
constexpr double CULL_SLACK = 2e-3, CULL_PAD = 1e-3, CULL_MARGIN = 0.02, CULL_MIN_DET = 1e-6, CULL_REL = 1e-6;

// The culling terms of one Gaussian: [half row span, 2 s' a, det, 1 / a, b / a], or an infinite span when it is not
// culled.
template <typename T>
void cull_terms(T* b) {
  const double a = b[2], bb = b[3], c = b[4], s = b[6] * (1 + CULL_SLACK) + CULL_PAD, det = a * c - bb * bb;
  const bool finite = std::isfinite(b[0]) && std::isfinite(b[1]) && std::isfinite(a) && std::isfinite(bb) &&
                      std::isfinite(c) && std::isfinite(s);
  const bool cull = finite && a > 0 && det > CULL_MIN_DET * a * c && s > 0;
  b[7] = cull ? T(std::sqrt(2 * s * a / det) + CULL_MARGIN) : T(INFINITY);
  b[8] = cull ? T(2 * s * a) : T(0);
  b[9] = cull ? T(det) : T(0);
  b[10] = cull ? T(1 / a) : T(0);
  b[11] = cull ? T(bb / a) : T(0);
}

// One tile's buffer; without cull, only the Gaussians' parameters and features (the backward needs no more).
template <typename T>
std::vector<T> gather_tile(const T* m, const T* con, const T* col, const T* op, const int32_t* ids, int64_t count,
                           int64_t D, bool cull = true) {
  const int64_t S = HEAD + D;
  std::vector<T> buf(count * S);
  for (int64_t k = 0; k < count; ++k) {
    const int64_t n = ids[k];
    T* b = buf.data() + k * S;
    b[0] = m[2 * n], b[1] = m[2 * n + 1];
    b[2] = con[3 * n], b[3] = con[3 * n + 1], b[4] = con[3 * n + 2];
    b[5] = op[n];
    if (cull) {
      b[6] = std::log(op[n] / T(ALPHA_MIN)) + T(1e-3);
      cull_terms(b);
    }
    for (int64_t d = 0; d < D; ++d) b[HEAD + d] = col[D * n + d];
  }
  return buf;
}

// Counts of (pixel, Gaussian) pairs, when asked for: those the loop visits (each of a tile row's lanes, for every
// Gaussian of the tile's list until the row's pixels are all opaque), those whose sigma it evaluates (the lanes
// culling leaves) and those it composites.
struct Pairs {
  int64_t visited = 0, evaluated = 0, composited = 0;
};

// max(0, ceil(v)) clamped at lanes, and floor(v) clamped to [-1, lanes - 1], without a library call; NaN gives the
// lower end.
inline int64_t ceil_in(double v, int64_t lanes) {
  v = v > -1.0 ? (v < double(lanes) ? v : double(lanes)) : -1.0;
  const int64_t i = (int64_t)v;  // truncated towards 0: the ceiling for v <= 0
  return std::max<int64_t>(0, i + (double(i) < v));
}

inline int64_t floor_in(double v, int64_t lanes) {
  v = v > -1.0 ? (v < double(lanes - 1) ? v : double(lanes - 1)) : -1.0;
  const int64_t i = (int64_t)v;  // truncated towards 0: the floor for v >= 0
  return i - (double(i) > v);
}

// One tile row's pixels, composited together: each Gaussian's sigma at the row's pixels it can reach
// first (branch-free over that span, so the compiler vectorises it), then the per-pixel work of those it reaches,
// pixel by pixel. Every pixel sees the same operations in the same order as alone, so the results are the same to
// the bit.
template <typename T>
struct Row {
  T px[TILE], sigma[TILE];
  int32_t hit[TILE];
  int64_t x0, lo = 0, hi = 0;  // the lanes [lo, hi) the last reach evaluated

  Row(int64_t x0_) : x0(x0_) {
    for (int64_t l = 0; l < TILE; ++l) px[l] = (x0 + l) + T(0.5);
  }

  // The lanes of [0, lanes) whose pixel centres can lie in Gaussian b's ellipse at row py; false when none can.
  bool span(const T* b, T py, int64_t lanes) {
    const double dy = double(py) - b[1];
    lo = 0, hi = 0;
    if (std::abs(dy) > b[7]) return false;
    hi = lanes;
    if (b[7] == INFINITY) return true;
    const double q = b[8] - b[9] * dy * dy, shift = b[11] * dy, reach = (q > 0 ? std::sqrt(q) : 0.0) * b[10];
    const double half = reach + CULL_REL * (reach + std::abs(shift)) + CULL_MARGIN, centre = b[0] - shift;
    lo = ceil_in(centre - half - 0.5 - x0, lanes);
    hi = floor_in(centre + half - 0.5 - x0, lanes) + 1;
    return lo < hi;
  }

  // sigma of Gaussian b at the pixels [lo, hi) of row py; hit: reachable (alpha can pass 1/255) where open; true if
  // any. Lanes outside [lo, hi) are not touched: the caller walks [lo, hi) only.
  bool reach(const T* b, T py, const int32_t* open, int64_t lanes) {
    if (!span(b, py, lanes)) return false;
    const T dy = py - b[1], yy = b[4] * dy * dy;
    int32_t any = 0;
    for (int64_t l = lo; l < hi; ++l) {
      const T dx = px[l] - b[0];
      sigma[l] = T(0.5) * (b[2] * dx * dx + yy) + b[3] * dx * dy;
      hit[l] = open[l] & !(sigma[l] < 0) & !(sigma[l] > b[6]);
      any |= hit[l];
    }
    return any != 0;
  }
};

// The Gaussians of one tile that reach each of its rows, in list (depth) order: row r's are ids[off[r], off[r + 1]).
// A Gaussian reaches a row where Row::span's first test passes (the same test, so the lists hold exactly the pairs
// that test would let through).
struct RowLists {
  int64_t off[TILE + 1];
  std::vector<int32_t> ids;
};

template <typename T>
void row_lists(const std::vector<T>& buf, int64_t count, int64_t S, int64_t y0, int64_t rows, RowLists& out,
               std::vector<std::pair<int32_t, int32_t>>& spans) {
  spans.resize(count);
  int64_t per_row[TILE] = {0};
  for (int64_t k = 0; k < count; ++k) {
    const T* b = buf.data() + k * S;
    const double my = b[1], ry = b[7];
    int64_t r0 = 0, r1 = rows;
    if (std::isfinite(my) && std::isfinite(ry)) {  // rows outside [my - ry, my + ry], with one row to spare
      r0 = std::clamp<int64_t>((int64_t)std::floor(my - ry - 0.5 - y0) - 1, 0, rows);
      r1 = std::clamp<int64_t>((int64_t)std::ceil(my + ry - 0.5 - y0) + 2, 0, rows);
    }
    int32_t first = 0, end = 0;
    for (int64_t r = r0; r < r1; ++r) {
      const T py = (y0 + r) + T(0.5);
      if (std::abs(double(py) - b[1]) > b[7]) continue;
      if (end == 0) first = (int32_t)r;
      end = (int32_t)r + 1;
    }
    spans[k] = {first, end};
    for (int64_t r = first; r < end; ++r) ++per_row[r];
  }
  out.off[0] = 0;
  for (int64_t r = 0; r < TILE; ++r) out.off[r + 1] = out.off[r] + per_row[r];
  out.ids.resize(out.off[TILE]);
  int64_t fill[TILE];
  std::copy(out.off, out.off + TILE, fill);
  for (int64_t k = 0; k < count; ++k)
    for (int64_t r = spans[k].first; r < spans[k].second; ++r) out.ids[fill[r]++] = (int32_t)k;
}

// One tile's composited pairs in compositing order: key (position in the tile's list << 4 | lane), exp(-sigma);
// row r's are [rows[r - 1], rows[r]) (rows[-1] = 0).
static_assert(TILE == 16, "a pair's key keeps its lane in 4 bits");
constexpr int64_t MAX_RECORDED_LIST = int64_t(1) << 27;  // list positions that fit a key
template <typename T>
struct TilePairs {
  std::vector<int32_t> keys;
  std::vector<T> vis;
  int64_t rows[TILE] = {0};
};

// What one thread reuses from tile to tile.
template <typename T>
struct TileScratch {
  std::vector<T> acc;
  RowLists lists;
  std::vector<std::pair<int32_t, int32_t>> spans;
};

// task(i, scratch) for every tile i in [0, count), on torch's threads (or this one when serial), each thread taking
// the next tile when it is free: tiles differ widely in cost, and a tile's result does not depend on its thread.
template <typename Scratch, typename F>
void each_tile(int64_t count, bool serial, const F& task) {
  std::atomic<int64_t> next{0};
  const auto worker = [&](int64_t, int64_t) {
    Scratch scratch;
    for (int64_t i; (i = next++) < count;) task(i, scratch);
  };
  if (serial) {
    worker(0, 1);
  } else {
    at::parallel_for(0, at::get_num_threads(), 1, worker);
  }
}

// Composites every tile, recording its composited pairs into kept[tile] when kept is given; with counts, also
// tallies the pairs (on one thread, so the tally needs no lock).
template <typename T>
void forward_tiles(const at::Tensor& means2d, const at::Tensor& conics, const at::Tensor& colors,
                   const at::Tensor& opacities, const at::Tensor& offsets, const at::Tensor& ids, const Grid& g,
                   int64_t width, int64_t height, at::Tensor& out, at::Tensor& alpha,
                   std::vector<TilePairs<T>>* kept = nullptr, Pairs* counts = nullptr) {
  const int64_t N = means2d.size(1), D = colors.size(2), S = HEAD + D;
  const T* m = means2d.data_ptr<T>();
  const T* con = conics.data_ptr<T>();
  const T* col = colors.data_ptr<T>();
  const T* op = opacities.data_ptr<T>();
  const int64_t* off = offsets.data_ptr<int64_t>();
  const int32_t* id = ids.data_ptr<int32_t>();
  T* o = out.data_ptr<T>();
  T* a = alpha.data_ptr<T>();
  Pairs* pairs = counts;
  each_tile<TileScratch<T>>(g.cams * g.tiles(), counts != nullptr, [&](int64_t i, TileScratch<T>& scratch) {
    std::vector<T>& acc = scratch.acc;
    RowLists& lists = scratch.lists;
    acc.resize(TILE * D);
    const int64_t c = i / g.tiles(), t = i % g.tiles();
    const int64_t x0 = (t % g.tiles_x) * TILE, y0 = (t / g.tiles_x) * TILE, lanes = std::min(TILE, width - x0);
    const int64_t start = off[i], count = off[i + 1] - off[i];
    auto buf = gather_tile<T>(m + c * N * 2, con + c * N * 3, col + c * N * D, op + c * N, id + start, count, D);
    Row<T> row(x0);
    const int64_t rows = std::min(TILE, height - y0);
    row_lists(buf, count, S, y0, rows, lists, scratch.spans);
    TilePairs<T>* record = kept ? &(*kept)[i] : nullptr;
    for (int64_t y = y0; y < y0 + rows; ++y) {
      const T py = y + T(0.5);
      T trans[TILE];
      int32_t open[TILE];
      for (int64_t j = 0; j < TILE; ++j) trans[j] = 1, open[j] = j < lanes;
      std::fill(acc.begin(), acc.end(), T(0));
      int64_t alive = lanes, stop = count;  // stop: the list position at which every pixel was opaque
      for (int64_t e = lists.off[y - y0]; e < lists.off[y - y0 + 1] && alive > 0; ++e) {
        const int64_t k = lists.ids[e];
        const T* b = buf.data() + k * S;
        const bool reached = row.reach(b, py, open, lanes);
        if (pairs) pairs->evaluated += std::max<int64_t>(0, row.hi - row.lo);
        if (!reached) continue;
        for (int64_t j = row.lo; j < row.hi; ++j) {
          if (!row.hit[j]) continue;
          const T vis = std::exp(-row.sigma[j]), al = std::min(T(ALPHA_MAX), b[5] * vis);
          if (al < T(ALPHA_MIN)) continue;
          const T next = trans[j] * (1 - al);
          if (next <= T(T_MIN)) {
            open[j] = 0, --alive;
            if (alive == 0) stop = k + 1;
            continue;
          }
          for (int64_t d = 0; d < D; ++d) acc[j * D + d] += b[HEAD + d] * al * trans[j];
          trans[j] = next;
          if (record) record->keys.push_back((int32_t)(k << 4 | j)), record->vis.push_back(vis);
          if (pairs) ++pairs->composited;
        }
      }
      if (pairs) pairs->visited += TILE * stop;
      if (record) std::fill(record->rows + (y - y0), record->rows + TILE, (int64_t)record->keys.size());
      for (int64_t j = 0; j < lanes; ++j) {
        const int64_t p = (c * height + y) * width + x0 + j;
        for (int64_t d = 0; d < D; ++d) o[p * D + d] = acc[j * D + d];
        a[p] = 1 - trans[j];
      }
    }
  });
}

// Gradients of one tile into its slots from its composited pairs (keys, vis; row r's in [rows_off[r],
// rows_off[r + 1])): per listed Gaussian, mean (2), conic (3), opacity (1), features (D). Each row's pairs are
// walked back to front a Gaussian at a time, its lanes in order, so each slot takes its pixels' terms in pixel
// order.
template <typename T>
void backward_tile(const std::vector<T>& buf, int64_t D, int64_t x0, int64_t y0, int64_t width, int64_t height,
                   int64_t c, const int32_t* keys, const T* vis, const int64_t* rows_off, const T* alpha,
                   const T* v_out, const T* v_alpha, T* slots, std::vector<T>& behind) {
  const int64_t S = HEAD + D, G = 6 + D, lanes = std::min(TILE, width - x0), rows = std::min(TILE, height - y0);
  behind.resize(TILE * D);
  for (int64_t r = 0; r < rows; ++r) {
    const T py = (y0 + r) + T(0.5);
    const int64_t p0 = (c * height + y0 + r) * width + x0;
    T t_final[TILE], trans[TILE];
    for (int64_t j = 0; j < TILE; ++j) t_final[j] = trans[j] = j < lanes ? 1 - alpha[p0 + j] : T(1);
    std::fill(behind.begin(), behind.end(), T(0));
    for (int64_t end = rows_off[r + 1], first; end > rows_off[r]; end = first) {
      const int32_t k = keys[end - 1] >> 4;
      for (first = end - 1; first > rows_off[r] && (keys[first - 1] >> 4) == k; --first) {
      }
      const T* b = buf.data() + (int64_t)k * S;
      T* s = slots + (int64_t)k * G;
      const T dy = py - b[1];
      for (int64_t e = first; e < end; ++e) {
        const int64_t j = keys[e] & (TILE - 1), p = p0 + j;
        const T dx = ((x0 + j) + T(0.5)) - b[0];
        const T raw = b[5] * vis[e], al = std::min(T(ALPHA_MAX), raw);
        const T ra = 1 / (1 - al);
        trans[j] *= ra;
        const T fac = al * trans[j];
        T v_al = t_final[j] * ra * v_alpha[p];
        T* bh = behind.data() + j * D;
        for (int64_t d = 0; d < D; ++d) {
          const T g = v_out[p * D + d];
          s[6 + d] += fac * g;
          v_al += (b[HEAD + d] * trans[j] - bh[d] * ra) * g;
          bh[d] += b[HEAD + d] * fac;
        }
        if (raw <= T(ALPHA_MAX)) {
          const T v_sigma = -raw * v_al;
          s[0] -= v_sigma * (b[2] * dx + b[3] * dy);
          s[1] -= v_sigma * (b[3] * dx + b[4] * dy);
          s[2] += T(0.5) * v_sigma * dx * dx;
          s[3] += v_sigma * dx * dy;
          s[4] += T(0.5) * v_sigma * dy * dy;
          s[5] += vis[e] * v_al;
        }
      }
    }
  }
}

// The tiles' recorded pairs in one set of tensors: offsets [tiles * TILE + 1] per tile row, keys [P], vis [P].
template <typename T>
std::tuple<at::Tensor, at::Tensor, at::Tensor> flatten(const std::vector<TilePairs<T>>& kept,
                                                       const at::TensorOptions& opts) {
  const int64_t tiles = (int64_t)kept.size();
  at::Tensor offsets = at::empty({tiles * TILE + 1}, at::kLong);
  int64_t* off = offsets.data_ptr<int64_t>();
  off[0] = 0;
  for (int64_t i = 0; i < tiles; ++i)
    for (int64_t r = 0; r < TILE; ++r) off[i * TILE + r + 1] = off[i * TILE] + kept[i].rows[r];
  at::Tensor keys = at::empty({off[tiles * TILE]}, at::kInt), vis = at::empty({off[tiles * TILE]}, opts);
  int32_t* kp = keys.data_ptr<int32_t>();
  T* vp = vis.data_ptr<T>();
  at::parallel_for(0, tiles, 1, [&](int64_t i0, int64_t i1) {
    for (int64_t i = i0; i < i1; ++i) {
      std::copy(kept[i].keys.begin(), kept[i].keys.end(), kp + off[i * TILE]);
      std::copy(kept[i].vis.begin(), kept[i].vis.end(), vp + off[i * TILE]);
    }
  });
  return {offsets, keys, vis};
}

void check_inputs(const at::Tensor& means2d, const at::Tensor& conics, const at::Tensor& colors,
                  const at::Tensor& opacities) {
  TORCH_CHECK(means2d.dim() == 3 && means2d.size(2) == 2, "means2d must be [C, N, 2]");
  const auto C = means2d.size(0), N = means2d.size(1);
  TORCH_CHECK(conics.sizes() == at::IntArrayRef({C, N, 3}), "conics must be [C, N, 3]");
  TORCH_CHECK(colors.dim() == 3 && colors.size(0) == C && colors.size(1) == N, "colors must be [C, N, D]");
  TORCH_CHECK(opacities.sizes() == at::IntArrayRef({C, N}), "opacities must be [C, N]");
  for (const auto* t : {&means2d, &conics, &colors, &opacities}) {
    TORCH_CHECK(t->device().is_cpu() && t->is_contiguous(), "inputs must be contiguous CPU tensors");
    TORCH_CHECK(t->scalar_type() == means2d.scalar_type(), "inputs must share one floating dtype");
  }
}

// Features [C, H, W, D], alpha [C, H, W], the tile lists (offsets, ids) and, when record is set, the composited pairs
// (offsets per tile row, keys, exp(-sigma)) that rasterize_bwd walks.
std::tuple<at::Tensor, at::Tensor, at::Tensor, at::Tensor, at::Tensor, at::Tensor, at::Tensor> rasterize_fwd(
    const at::Tensor& means2d, const at::Tensor& conics, const at::Tensor& colors, const at::Tensor& opacities,
    const at::Tensor& depths, const at::Tensor& radii, int64_t width, int64_t height, bool record) {
  check_inputs(means2d, conics, colors, opacities);
  TORCH_CHECK(width > 0 && height > 0, "image size must be positive");
  const Grid g{means2d.size(0), (width + TILE - 1) / TILE, (height + TILE - 1) / TILE};
  const auto opts = means2d.options();
  at::Tensor out = at::zeros({g.cams, height, width, colors.size(2)}, opts);
  at::Tensor alpha = at::zeros({g.cams, height, width}, opts);
  at::Tensor offsets, ids, pair_offsets = at::zeros({1}, at::kLong), keys = at::empty({0}, at::kInt);
  at::Tensor vis = at::empty({0}, opts);
  AT_DISPATCH_FLOATING_TYPES(means2d.scalar_type(), "rasterize_fwd", [&] {
    std::tie(offsets, ids) = bin<scalar_t>(means2d, radii.contiguous().to(means2d.scalar_type()),
                                           depths.contiguous(), g);
    const int64_t* off = offsets.data_ptr<int64_t>();
    for (int64_t i = 0; record && i < g.cams * g.tiles(); ++i)
      TORCH_CHECK(off[i + 1] - off[i] < MAX_RECORDED_LIST, "a tile lists too many Gaussians to record its pairs");
    std::vector<TilePairs<scalar_t>> kept(record ? g.cams * g.tiles() : 0);
    forward_tiles<scalar_t>(means2d, conics, colors, opacities, offsets, ids, g, width, height, out, alpha,
                            record ? &kept : nullptr);
    if (record) std::tie(pair_offsets, keys, vis) = flatten(kept, opts);
  });
  return {out, alpha, offsets, ids, pair_offsets, keys, vis};
}

// The forward's pair counts [visited, evaluated, composited] (one thread; for benchmarks, not for training).
at::Tensor rasterize_pairs(const at::Tensor& means2d, const at::Tensor& conics, const at::Tensor& colors,
                           const at::Tensor& opacities, const at::Tensor& depths, const at::Tensor& radii, int64_t width,
                           int64_t height) {
  check_inputs(means2d, conics, colors, opacities);
  const Grid g{means2d.size(0), (width + TILE - 1) / TILE, (height + TILE - 1) / TILE};
  const auto opts = means2d.options();
  at::Tensor out = at::zeros({g.cams, height, width, colors.size(2)}, opts);
  at::Tensor alpha = at::zeros({g.cams, height, width}, opts);
  Pairs counts;
  AT_DISPATCH_FLOATING_TYPES(means2d.scalar_type(), "rasterize_pairs", [&] {
    auto [offsets, ids] = bin<scalar_t>(means2d, radii.contiguous().to(means2d.scalar_type()), depths.contiguous(), g);
    forward_tiles<scalar_t>(means2d, conics, colors, opacities, offsets, ids, g, width, height, out, alpha, nullptr,
                            &counts);
  });
  at::Tensor result = at::empty({3}, at::kLong);
  result[0] = counts.visited, result[1] = counts.evaluated, result[2] = counts.composited;
  return result;
}

// Gradients of means2d, conics, colors and opacities from those of the features and alpha, by rasterize_fwd's
// recorded pairs.
std::tuple<at::Tensor, at::Tensor, at::Tensor, at::Tensor> rasterize_bwd(
    const at::Tensor& means2d, const at::Tensor& conics, const at::Tensor& colors, const at::Tensor& opacities,
    const at::Tensor& offsets, const at::Tensor& ids, const at::Tensor& alpha, const at::Tensor& pair_offsets,
    const at::Tensor& keys, const at::Tensor& vis, const at::Tensor& v_out, const at::Tensor& v_alpha) {
  check_inputs(means2d, conics, colors, opacities);
  const int64_t C = means2d.size(0), N = means2d.size(1), D = colors.size(2), G = 6 + D;
  const int64_t height = alpha.size(1), width = alpha.size(2);
  const Grid g{C, (width + TILE - 1) / TILE, (height + TILE - 1) / TILE};
  TORCH_CHECK(pair_offsets.numel() == g.cams * g.tiles() * TILE + 1 && keys.numel() == vis.numel(),
              "the recorded pairs do not match the image: render with record=True");
  at::Tensor v_means = at::zeros_like(means2d), v_conics = at::zeros_like(conics);
  at::Tensor v_colors = at::zeros_like(colors), v_opac = at::zeros_like(opacities);
  AT_DISPATCH_FLOATING_TYPES(means2d.scalar_type(), "rasterize_bwd", [&] {
    using T = scalar_t;
    const int64_t* off = offsets.data_ptr<int64_t>();
    const int32_t* id = ids.data_ptr<int32_t>();
    const at::Tensor vo = v_out.contiguous(), va = v_alpha.contiguous();
    std::vector<T> slots(ids.numel() * G, T(0));
    const int64_t* pair_off = pair_offsets.data_ptr<int64_t>();
    each_tile<std::vector<T>>(g.cams * g.tiles(), false, [&](int64_t i, std::vector<T>& behind) {
      const int64_t c = i / g.tiles(), t = i % g.tiles(), count = off[i + 1] - off[i];
      if (pair_off[(i + 1) * TILE] == pair_off[i * TILE]) return;
      auto buf = gather_tile<T>(means2d.data_ptr<T>() + c * N * 2, conics.data_ptr<T>() + c * N * 3,
                                colors.data_ptr<T>() + c * N * D, opacities.data_ptr<T>() + c * N, id + off[i], count,
                                D, false);
      backward_tile<T>(buf, D, (t % g.tiles_x) * TILE, (t / g.tiles_x) * TILE, width, height, c,
                       keys.data_ptr<int32_t>(), vis.data_ptr<T>(), pair_off + i * TILE, alpha.data_ptr<T>(),
                       vo.data_ptr<T>(), va.data_ptr<T>(), slots.data() + off[i] * G, behind);
    });
    T* vm = v_means.data_ptr<T>();
    T* vc = v_conics.data_ptr<T>();
    T* vf = v_colors.data_ptr<T>();
    T* vp = v_opac.data_ptr<T>();
    at::parallel_for(0, C, 1, [&](int64_t c0, int64_t c1) {
      for (int64_t c = c0; c < c1; ++c) {
        for (int64_t k = off[c * g.tiles()]; k < off[(c + 1) * g.tiles()]; ++k) {
          const int64_t n = c * N + id[k];
          const T* s = slots.data() + k * G;
          vm[2 * n] += s[0], vm[2 * n + 1] += s[1];
          vc[3 * n] += s[2], vc[3 * n + 1] += s[3], vc[3 * n + 2] += s[4];
          vp[n] += s[5];
          for (int64_t d = 0; d < D; ++d) vf[D * n + d] += s[6 + d];
        }
      }
    });
  });
  return {v_means, v_conics, v_colors, v_opac};
}

}  // namespace

TORCH_LIBRARY(grasplat_splat, m) {
  m.def("rasterize_fwd(Tensor means2d, Tensor conics, Tensor colors, Tensor opacities, Tensor depths, "
        "Tensor radii, int width, int height, bool record) -> (Tensor, Tensor, Tensor, Tensor, Tensor, Tensor, Tensor)");
  m.def("rasterize_bwd(Tensor means2d, Tensor conics, Tensor colors, Tensor opacities, Tensor offsets, "
        "Tensor ids, Tensor alpha, Tensor pair_offsets, Tensor keys, Tensor vis, Tensor v_out, Tensor v_alpha) "
        "-> (Tensor, Tensor, Tensor, Tensor)");
  m.def("rasterize_pairs(Tensor means2d, Tensor conics, Tensor colors, Tensor opacities, Tensor depths, "
        "Tensor radii, int width, int height) -> Tensor");
}

TORCH_LIBRARY_IMPL(grasplat_splat, CPU, m) {
  m.impl("rasterize_fwd", &rasterize_fwd);
  m.impl("rasterize_bwd", &rasterize_bwd);
  m.impl("rasterize_pairs", &rasterize_pairs);
}
