// The fast implementation of DESIGN §2: exact integer box sums of the centred powers on the
// stride grid only, bilinear expansion of the node statistics, then one fused per-pixel pass
// (interpolation, contrast image, HSL, thresholds) written as straight-line float code the
// compiler vectorises.
#include "floornav/vision/internal/fast_segmenter.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "floornav/core/check.h"
#include "floornav/vision/internal/stages.h"

namespace floornav::vision::internal {

namespace {

// Moments below this (grey levels^4) are rounding noise of perfectly flat windows: the
// reference, which works in doubles, sees ~1e-5 there; both treat them as zero.
constexpr double kMinMoment = 1e-3;

inline int Reflect101(int i, int n) {
  if (i < 0) return -i;
  if (i >= n) return 2 * n - 2 - i;
  return i;
}

// The per-pixel classification shared by the fused pass, the patch and the debug images.
struct PixelParams {
  float l_ref, h_ref;
  float a_l, b_l, a_h, b_h;
  float min_sat, shadow, reflection;
};

struct Hsl {
  float h, l;
  bool low_saturation;
};

// `bgr`: contrast image values in [0, 1]. Same formulas as OpenCV's float BGR2HLS.
inline Hsl ToHsl(float b, float g, float r, float min_sat) {
  const float vmax = std::max(std::max(r, g), b);
  const float vmin = std::min(std::min(r, g), b);
  const float diff = vmax - vmin;
  const float l = (vmax + vmin) * 0.5f;
  const bool chroma = diff > FLT_EPSILON;
  const float denom = l < 0.5f ? vmax + vmin : 2.0f - vmax - vmin;
  // max() rather than a select keeps the division unconditional, so the loop vectorises.
  const float k = 60.0f / std::max(diff, FLT_EPSILON);
  const float h_gb = vmax == g ? (b - r) * k + 120.0f : (r - g) * k + 240.0f;
  float h = vmax == r ? (g - b) * k : h_gb;
  h = h < 0.0f ? h + 360.0f : h;
  h = chroma ? h : 0.0f;
  const bool low_saturation = !chroma | (diff < min_sat * denom);
  return {h, l, low_saturation};
}

inline bool IsFloor(const Hsl& p, float f, const PixelParams& q) {
  const float t_l = q.a_l + q.b_l * f;
  const float t_h = q.a_h + q.b_h * f;
  float dh = std::fabs(p.h - q.h_ref);
  dh = std::min(dh, 360.0f - dh);
  const bool light_ok = (q.l_ref - p.l < t_l * q.shadow) & (p.l - q.l_ref < t_l * q.reflection);
  return light_ok & (p.low_saturation | (dh < t_h));
}

}  // namespace

void GridAxis::Build(int n_px, int stride_px) {
  nodes.clear();
  for (int x = 0; x < n_px - 1; x += stride_px) nodes.push_back(x);
  nodes.push_back(n_px - 1);
  if (nodes.size() == 1) nodes.push_back(n_px - 1);  // n_px == 1: a degenerate segment
  left.resize(n_px);
  weight.resize(n_px);
  int j = 0;
  for (int x = 0; x < n_px; ++x) {
    while (j + 2 < static_cast<int>(nodes.size()) && x >= nodes[j + 1]) ++j;
    left[x] = j;
    const int span = nodes[j + 1] - nodes[j];
    weight[x] = span > 0 ? static_cast<float>(x - nodes[j]) / static_cast<float>(span) : 0.0f;
  }
}

FastSegmenter::FastSegmenter(const SegmentationOptions& options)
    : options_(options), workers_(static_cast<std::size_t>(std::max(1, options.threads))) {}

template <class F>
void FastSegmenter::Parallel(int n, F&& body) {
  const int threads = std::min<int>(static_cast<int>(workers_.size()), n);
  if (threads <= 1) {
    body(0, n, workers_[0]);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads - 1));
  for (int t = 1; t < threads; ++t) {
    const int begin = n * t / threads, end = n * (t + 1) / threads;
    pool.emplace_back([&, begin, end, t] { body(begin, end, workers_[t]); });
  }
  body(0, n / threads, workers_[0]);
  for (auto& th : pool) th.join();
}

void FastSegmenter::Resize(cv::Size working) {
  if (working == size_) return;
  size_ = working;
  ax_.Build(working.width, options_.stride_px);
  ay_.Build(working.height, options_.stride_px);
  const std::size_t n_nodes = ax_.nodes.size() * ay_.nodes.size();
  for (int c = 0; c < 3; ++c) {
    node_mu_[c].assign(n_nodes, 0.0f);
    node_m_[c].assign(n_nodes, 0.0);
  }
  for (auto& w : workers_) {
    for (auto& s : w.sums123) s.assign(working.width, 0);
    for (auto& s : w.sums4_u32) s.assign(working.width, 0);
    for (auto& s : w.sums4_f64) s.assign(working.width, 0.0);
    for (auto& s : w.node_sums) s.assign(ax_.nodes.size(), 0.0);
    for (auto& s : w.block_i32) s.assign(ax_.nodes.size(), 0);
    for (auto& set : w.lower) {
      for (auto& channel : set) {
        for (auto& s : channel) s.assign(working.width, 0);
      }
    }
    w.block_f64.assign(ax_.nodes.size(), 0.0);
  }
  expanded_.create(static_cast<int>(ay_.nodes.size()) * 6, working.width, CV_32F);
}

namespace {

// Adds the centred powers of one image row to the column sums (the hot loop of the
// statistics for windows other than 7; int16 products widen to int32 so the vectoriser can use
// 16-bit multiplies).
template <class Acc4>
inline __attribute__((always_inline)) void AccumulateRowBody(const std::uint8_t* __restrict p,
                                                             int n, std::int32_t* __restrict s1,
                                                             std::int32_t* __restrict s2,
                                                             std::int32_t* __restrict s3,
                                                             Acc4* __restrict s4) {
  for (int x = 0; x < n; ++x) {
    const std::int16_t v = static_cast<std::int16_t>(p[x] - 128);
    const std::int16_t v2 = static_cast<std::int16_t>(v * v);
    s1[x] += v;
    s2[x] += v2;
    s3[x] += static_cast<std::int32_t>(v2) * v;
    s4[x] += static_cast<Acc4>(static_cast<std::int32_t>(v2) * v2);
  }
}

FLOORNAV_VISION_SIMD void AccumulateRow(const std::uint8_t* __restrict p, int n,
                                        std::int32_t* __restrict s1, std::int32_t* __restrict s2,
                                        std::int32_t* __restrict s3, std::uint32_t* __restrict s4) {
  AccumulateRowBody(p, n, s1, s2, s3, s4);
}

FLOORNAV_VISION_SIMD void AccumulateRow(const std::uint8_t* __restrict p, int n,
                                        std::int32_t* __restrict s1, std::int32_t* __restrict s2,
                                        std::int32_t* __restrict s3, double* __restrict s4) {
  AccumulateRowBody(p, n, s1, s2, s3, s4);
}

// Sums of the centred powers v..v^4 of three rows (one half of a 7-row window).
struct Powers {
  std::int32_t a1 = 0, a2 = 0, a3 = 0;
  std::uint32_t a4 = 0;
  inline __attribute__((always_inline)) void Add(std::uint8_t p) {
    const std::int16_t v = static_cast<std::int16_t>(p - 128);
    const std::int16_t v2 = static_cast<std::int16_t>(v * v);
    a1 += v;
    a2 += v2;
    a3 += static_cast<std::int32_t>(v2) * v;
    a4 += static_cast<std::uint32_t>(static_cast<std::int32_t>(v2) * v2);
  }
};

FLOORNAV_VISION_SIMD void AccumulateRows3(const std::uint8_t* __restrict r0,
                                          const std::uint8_t* __restrict r1,
                                          const std::uint8_t* __restrict r2, int n,
                                          std::int32_t* __restrict o1, std::int32_t* __restrict o2,
                                          std::int32_t* __restrict o3,
                                          std::uint32_t* __restrict o4) {
  for (int x = 0; x < n; ++x) {
    Powers p;
    p.Add(r0[x]);
    p.Add(r1[x]);
    p.Add(r2[x]);
    o1[x] = p.a1;
    o2[x] = p.a2;
    o3[x] = p.a3;
    o4[x] = p.a4;
  }
}

// The 7-row window of a node row 4 rows below the previous one: its upper three rows are the
// previous window's lower three (u*), so only the centre row `rc` and the lower rows r0..r2
// are summed here; the lower rows' sums go to l* for the next node row.
FLOORNAV_VISION_SIMD void Window7Shared(
    const std::uint8_t* __restrict rc, const std::uint8_t* __restrict r0,
    const std::uint8_t* __restrict r1, const std::uint8_t* __restrict r2, int n,
    const std::int32_t* __restrict u1, const std::int32_t* __restrict u2,
    const std::int32_t* __restrict u3, const std::uint32_t* __restrict u4,
    std::int32_t* __restrict l1, std::int32_t* __restrict l2, std::int32_t* __restrict l3,
    std::uint32_t* __restrict l4, std::int32_t* __restrict s1, std::int32_t* __restrict s2,
    std::int32_t* __restrict s3, std::uint32_t* __restrict s4) {
  for (int x = 0; x < n; ++x) {
    Powers p;
    p.Add(r0[x]);
    p.Add(r1[x]);
    p.Add(r2[x]);
    l1[x] = p.a1;
    l2[x] = p.a2;
    l3[x] = p.a3;
    l4[x] = p.a4;
    p.Add(rc[x]);
    s1[x] = p.a1 + u1[x];
    s2[x] = p.a2 + u2[x];
    s3[x] = p.a3 + u3[x];
    s4[x] = p.a4 + u4[x];
  }
}

// Mean and 4th-order central moment of the node windows from their sums of v..v^4 (v =
// I - 128; `n` pixels per window), vectorised over the nodes of a row.
FLOORNAV_VISION_SIMD void NodeMoments(const double* __restrict t1, const double* __restrict t2,
                                      const double* __restrict t3, const double* __restrict t4,
                                      int nx, double n, float* __restrict mu,
                                      double* __restrict moment) {
  for (int i = 0; i < nx; ++i) {
    const double e1 = t1[i] / n, e2 = t2[i] / n;
    const double e3 = t3[i] / n, e4 = t4[i] / n;
    const double e1s = e1 * e1;
    const double m = e4 - 4.0 * e1 * e3 + 6.0 * e1s * e2 - 3.0 * e1s * e1s;
    moment[i] = m < kMinMoment ? 0.0 : m;
    mu[i] = static_cast<float>(e1 + 128.0);
  }
}

// Window sums of 7 columns at the stride-4 nodes x = 4i, i in [1, nodes), from the column
// sums s1..s4 (s4 < 2^31: 7 rows of v^4 <= 2^28), vectorised: with the disjoint 4-column
// blocks q[k] = s[4k] + ... + s[4k + 3], the window of node i is q[i - 1] + q[i] - s[4i - 4].
FLOORNAV_VISION_SIMD void NodeSums7Stride4(const std::int32_t* __restrict s1,
                                           const std::int32_t* __restrict s2,
                                           const std::int32_t* __restrict s3,
                                           const std::int32_t* __restrict s4, int nodes,
                                           std::int32_t* __restrict q1, std::int32_t* __restrict q2,
                                           std::int32_t* __restrict q3, double* __restrict q4,
                                           double* __restrict t1, double* __restrict t2,
                                           double* __restrict t3, double* __restrict t4) {
  for (int k = 0; k < nodes; ++k) {
    q1[k] = s1[4 * k] + s1[4 * k + 1] + s1[4 * k + 2] + s1[4 * k + 3];
    q2[k] = s2[4 * k] + s2[4 * k + 1] + s2[4 * k + 2] + s2[4 * k + 3];
    q3[k] = s3[4 * k] + s3[4 * k + 1] + s3[4 * k + 2] + s3[4 * k + 3];
    q4[k] = static_cast<double>(s4[4 * k]) + static_cast<double>(s4[4 * k + 1]) +
            static_cast<double>(s4[4 * k + 2]) + static_cast<double>(s4[4 * k + 3]);
  }
  for (int i = 1; i < nodes; ++i) {
    t1[i] = static_cast<double>(q1[i - 1] + q1[i] - s1[4 * i - 4]);
    t2[i] = static_cast<double>(q2[i - 1] + q2[i] - s2[4 * i - 4]);
    t3[i] = static_cast<double>(q3[i - 1] + q3[i] - s3[4 * i - 4]);
    t4[i] = q4[i - 1] + q4[i] - static_cast<double>(s4[4 * i - 4]);
  }
}

// Bilinear expansion of a node row along x for stride 4: segment i covers pixels 4i..4i+3
// with the weights w[0..3] (the same floats GridAxis computes), one vector per segment.
FLOORNAV_VISION_SIMD void ExpandRow4(const float* __restrict node, int segments,
                                     const float* __restrict w, float* __restrict out) {
  const float w0 = w[0], w1 = w[1], w2 = w[2], w3 = w[3];
  for (int i = 0; i < segments; ++i) {
    const float a = node[i], d = node[i + 1] - a;
    out[4 * i] = a + w0 * d;
    out[4 * i + 1] = a + w1 * d;
    out[4 * i + 2] = a + w2 * d;
    out[4 * i + 3] = a + w3 * d;
  }
}

}  // namespace

void FastSegmenter::NodeRows(int j_begin, int j_end, Worker& worker) {
  const int w = size_.width, h = size_.height;
  const int half = options_.window_px / 2;
  const bool small_window = options_.window_px <= 15;
  const int nx = static_cast<int>(ax_.nodes.size());
  const double n = static_cast<double>(options_.window_px) * options_.window_px;
  int previous_yc = -1000, cur = 0;
  for (int j = j_begin; j < j_end; ++j) {
    const int yc = ay_.nodes[j];
    for (int c = 0; c < 3; ++c) {
      std::int32_t* s1 = worker.sums123[3 * c].data();
      std::int32_t* s2 = worker.sums123[3 * c + 1].data();
      std::int32_t* s3 = worker.sums123[3 * c + 2].data();
      if (options_.window_px == 7) {
        const std::uint8_t* rows[7];
        for (int t = -half; t <= half; ++t) {
          rows[t + half] = planes_[c].ptr<std::uint8_t>(Reflect101(yc + t, h));
        }
        // Lower-half sums of this node row go to buffer set `cur`; the upper half is the
        // previous node row's lower half when that row lies 4 rows up (the same rows).
        auto& lower = worker.lower[cur][c];
        auto& upper = worker.lower[1 - cur][c];
        if (previous_yc != yc - 4) {
          AccumulateRows3(rows[0], rows[1], rows[2], w, upper[0].data(), upper[1].data(),
                          upper[2].data(), reinterpret_cast<std::uint32_t*>(upper[3].data()));
        }
        Window7Shared(rows[3], rows[4], rows[5], rows[6], w, upper[0].data(), upper[1].data(),
                      upper[2].data(), reinterpret_cast<const std::uint32_t*>(upper[3].data()),
                      lower[0].data(), lower[1].data(), lower[2].data(),
                      reinterpret_cast<std::uint32_t*>(lower[3].data()), s1, s2, s3,
                      worker.sums4_u32[c].data());
      } else {
        std::fill(s1, s1 + w, 0);
        std::fill(s2, s2 + w, 0);
        std::fill(s3, s3 + w, 0);
        if (small_window) {
          std::fill(worker.sums4_u32[c].begin(), worker.sums4_u32[c].end(), 0u);
        } else {
          std::fill(worker.sums4_f64[c].begin(), worker.sums4_f64[c].end(), 0.0);
        }
        for (int t = -half; t <= half; ++t) {
          const std::uint8_t* p = planes_[c].ptr<std::uint8_t>(Reflect101(yc + t, h));
          if (small_window) {
            AccumulateRow(p, w, s1, s2, s3, worker.sums4_u32[c].data());
          } else {
            AccumulateRow(p, w, s1, s2, s3, worker.sums4_f64[c].data());
          }
        }
      }
      const std::uint32_t* s4u = worker.sums4_u32[c].data();
      const double* s4d = worker.sums4_f64[c].data();
      double* t1 = worker.node_sums[0].data();
      double* t2 = worker.node_sums[1].data();
      double* t3 = worker.node_sums[2].data();
      double* t4 = worker.node_sums[3].data();
      // The default window and stride: nodes 1 .. fast_end - 1 in one vectorised pass.
      int fast_end = 0;
      if (half == 3 && options_.stride_px == 4) {
        fast_end = std::min(nx - 1, (w - 4) / 4 + 1);
        if (fast_end > 1) {
          NodeSums7Stride4(s1, s2, s3, reinterpret_cast<const std::int32_t*>(s4u), fast_end,
                           worker.block_i32[0].data(), worker.block_i32[1].data(),
                           worker.block_i32[2].data(), worker.block_f64.data(), t1, t2, t3, t4);
        } else {
          fast_end = 0;
        }
      }
      for (int i = 0; i < nx; ++i) {
        if (i == 1 && fast_end > 1) i = fast_end;
        if (i >= nx) break;
        const int xc = ax_.nodes[i];
        std::int64_t a1 = 0, a2 = 0, a3 = 0;
        double a4 = 0.0;
        if (half == 3 && xc - 3 >= 0 && xc + 3 < w) {
          // The default window, unrolled (the loop control cost more than the adds).
          const int x0 = xc - 3;
          a1 = std::int64_t{s1[x0]} + s1[x0 + 1] + s1[x0 + 2] + s1[x0 + 3] + s1[x0 + 4] +
               s1[x0 + 5] + s1[x0 + 6];
          a2 = std::int64_t{s2[x0]} + s2[x0 + 1] + s2[x0 + 2] + s2[x0 + 3] + s2[x0 + 4] +
               s2[x0 + 5] + s2[x0 + 6];
          a3 = std::int64_t{s3[x0]} + s3[x0 + 1] + s3[x0 + 2] + s3[x0 + 3] + s3[x0 + 4] +
               s3[x0 + 5] + s3[x0 + 6];
          a4 = static_cast<double>(std::uint64_t{s4u[x0]} + s4u[x0 + 1] + s4u[x0 + 2] +
                                   s4u[x0 + 3] + s4u[x0 + 4] + s4u[x0 + 5] + s4u[x0 + 6]);
        } else if (xc - half >= 0 && xc + half < w) {
          if (small_window) {
            std::uint64_t u4 = 0;  // exact: at most 15 * 15 * 128^4 < 2^64
            for (int x = xc - half; x <= xc + half; ++x) {
              a1 += s1[x];
              a2 += s2[x];
              a3 += s3[x];
              u4 += s4u[x];
            }
            a4 = static_cast<double>(u4);
          } else {
            for (int x = xc - half; x <= xc + half; ++x) {
              a1 += s1[x];
              a2 += s2[x];
              a3 += s3[x];
              a4 += s4d[x];
            }
          }
        } else {
          for (int t = -half; t <= half; ++t) {
            const int x = Reflect101(xc + t, w);
            a1 += s1[x];
            a2 += s2[x];
            a3 += s3[x];
            a4 += small_window ? static_cast<double>(s4u[x]) : s4d[x];
          }
        }
        t1[i] = static_cast<double>(a1);
        t2[i] = static_cast<double>(a2);
        t3[i] = static_cast<double>(a3);
        t4[i] = a4;
      }
      const std::size_t row = static_cast<std::size_t>(j) * nx;
      NodeMoments(t1, t2, t3, t4, nx, n, node_mu_[c].data() + row, node_m_[c].data() + row);
    }
    previous_yc = yc;
    cur = 1 - cur;
  }
}

void FastSegmenter::ExpandNodeRows(int j_begin, int j_end) {
  const int w = size_.width;
  const int nx = static_cast<int>(ax_.nodes.size());
  const int* left = ax_.left.data();
  const float* weight = ax_.weight.data();
  const bool stride4 = options_.stride_px == 4 && nx > 2;
  std::vector<float> scaled(static_cast<std::size_t>(nx));
  for (int j = j_begin; j < j_end; ++j) {
    for (int q = 0; q < 6; ++q) {
      const float* node = nullptr;
      if (q < 3) {
        node = node_mu_[q].data() + static_cast<std::size_t>(j) * nx;
      } else {
        // node_m_ holds the normalised moment after Segment's normalisation step.
        const double* m = node_m_[q - 3].data() + static_cast<std::size_t>(j) * nx;
        for (int i = 0; i < nx; ++i) scaled[i] = static_cast<float>(m[i]);
        node = scaled.data();
      }
      float* out = expanded_.ptr<float>(6 * j + q);
      int x = 0;
      if (stride4) {
        // All segments but the last span exactly 4 pixels: weights 0, 1/4, 1/2, 3/4.
        ExpandRow4(node, nx - 2, weight, out);
        x = 4 * (nx - 2);
      }
      for (; x < w; ++x) {
        const float a = node[left[x]], b = node[left[x] + 1];
        out[x] = a + weight[x] * (b - a);
      }
    }
  }
}

namespace {

// Inputs of one row of the fused pass.
struct RowInputs {
  const float* top;  // 6 rows of width w: mu_b, mu_g, mu_r, mn_b, mn_g, mn_r (node row above)
  const float* bot;  // the same for the node row below
  float t;           // bilinear weight of `bot`
  const std::uint8_t *pb, *pg, *pr;
  int w;
};

// Steps 3 and 6 at pixel x of a row: the bilinear statistics, the contrast colour (0..255)
// and the filter f. Shared by every row kernel.
struct ContrastPixel {
  float b, g, r, f;
};

// (No __restrict here: restrict parameters of an inlined callee hide the caller's from the
// vectoriser's dependence analysis.)
inline __attribute__((always_inline)) ContrastPixel Contrast(const float* top, const float* bot,
                                                             float t, const std::uint8_t* pb,
                                                             const std::uint8_t* pg,
                                                             const std::uint8_t* pr, int w, int x) {
  const float mb = top[x] + t * (bot[x] - top[x]);
  const float mg = top[w + x] + t * (bot[w + x] - top[w + x]);
  const float mr = top[2 * w + x] + t * (bot[2 * w + x] - top[2 * w + x]);
  const float nb = top[3 * w + x] + t * (bot[3 * w + x] - top[3 * w + x]);
  const float ng = top[4 * w + x] + t * (bot[4 * w + x] - top[4 * w + x]);
  const float nr = top[5 * w + x] + t * (bot[5 * w + x] - top[5 * w + x]);
  return {mb + (static_cast<float>(pb[x]) - mb) * nb, mg + (static_cast<float>(pg[x]) - mg) * ng,
          mr + (static_cast<float>(pr[x]) - mr) * nr, (3.0f - (nb + ng + nr)) * (1.0f / 3.0f)};
}

constexpr float kInv255 = 1.0f / 255.0f;

// The paper's classification of one row (steps 3-4, 6-7), straight-line code for the
// vectoriser.
FLOORNAV_VISION_SIMD void PaperRow(const RowInputs& in, const PixelParams q, float min_f,
                                   std::uint8_t* __restrict out) {
  const float* __restrict top = in.top;
  const float* __restrict bot = in.bot;
  const std::uint8_t* __restrict pb = in.pb;
  const std::uint8_t* __restrict pg = in.pg;
  const std::uint8_t* __restrict pr = in.pr;
  const float t = in.t;
  const int w = in.w;
  for (int x = 0; x < w; ++x) {
    const ContrastPixel c = Contrast(top, bot, t, pb, pg, pr, w, x);
    const Hsl p = ToHsl(c.b * kInv255, c.g * kInv255, c.r * kInv255, q.min_sat);
    out[x] = (c.f >= min_f) & IsFloor(p, c.f, q) ? 255 : 0;
  }
}

// The colour-model variant: the contrast colour's bin, and the classification code
// (kCode*): kCodeEdge on texture edges and, in the rows whose classification the model's
// strips read, the paper's test: `strict` the unscaled test (kCodeFloor, else kCodeNot),
// `loose` also the scaled one (kCodeLoose where only that passes). Rows outside both strips
// need the edge flag only (the model overwrites the mask).
enum class ModelTests { kBinOnly, kStrict, kStrictAndLoose };

template <ModelTests kTests>
inline __attribute__((always_inline)) void ModelRowBody(const RowInputs& in, const PixelParams q,
                                                        const PixelParams loose, float min_f,
                                                        int levels, std::uint16_t* __restrict bin,
                                                        std::uint8_t* __restrict out) {
  const float* __restrict top = in.top;
  const float* __restrict bot = in.bot;
  const std::uint8_t* __restrict pb = in.pb;
  const std::uint8_t* __restrict pg = in.pg;
  const std::uint8_t* __restrict pr = in.pr;
  const float t = in.t;
  const int w = in.w;
  for (int x = 0; x < w; ++x) {
    const ContrastPixel c = Contrast(top, bot, t, pb, pg, pr, w, x);
    const bool edge = c.f < min_f;
    bin[x] = ColourBin(c.b, c.g, c.r, levels);
    if constexpr (kTests == ModelTests::kBinOnly) {
      out[x] = edge ? kCodeEdge : kCodeNot;
    } else {
      const Hsl p = ToHsl(c.b * kInv255, c.g * kInv255, c.r * kInv255, q.min_sat);
      if constexpr (kTests == ModelTests::kStrict) {
        const std::uint8_t code = IsFloor(p, c.f, q) ? kCodeFloor : kCodeNot;
        out[x] = edge ? kCodeEdge : code;
      } else {
        const std::uint8_t code =
            IsFloor(p, c.f, q) ? kCodeFloor : (IsFloor(p, c.f, loose) ? kCodeLoose : kCodeNot);
        out[x] = edge ? kCodeEdge : code;
      }
    }
  }
}

FLOORNAV_VISION_SIMD void ModelRow(ModelTests tests, const RowInputs& in, const PixelParams q,
                                   const PixelParams loose, float min_f, int levels,
                                   std::uint16_t* __restrict bin, std::uint8_t* __restrict out) {
  switch (tests) {
    case ModelTests::kBinOnly:
      ModelRowBody<ModelTests::kBinOnly>(in, q, loose, min_f, levels, bin, out);
      break;
    case ModelTests::kStrict:
      ModelRowBody<ModelTests::kStrict>(in, q, loose, min_f, levels, bin, out);
      break;
    case ModelTests::kStrictAndLoose:
      ModelRowBody<ModelTests::kStrictAndLoose>(in, q, loose, min_f, levels, bin, out);
      break;
  }
}

// One row of a 2x2 area average: the rounded mean (a + b + c + d + 2) >> 2, as
// cv::resize(INTER_AREA) computes it for a factor of two.
FLOORNAV_VISION_SIMD void HalvePlaneRow(const std::uint8_t* __restrict p0,
                                        const std::uint8_t* __restrict p1, int w,
                                        std::uint8_t* __restrict out) {
  for (int x = 0; x < w; ++x) {
    out[x] =
        static_cast<std::uint8_t>((p0[2 * x] + p0[2 * x + 1] + p1[2 * x] + p1[2 * x + 1] + 2) >> 2);
  }
}

// Nearest-neighbour upsampling by exactly two (what cv::resize INTER_NEAREST computes for
// that factor: source x = x / 2): each byte becomes a 16-bit pair, each row two rows.
FLOORNAV_VISION_SIMD void DoubleRow(const std::uint8_t* __restrict in, int n,
                                    std::uint16_t* __restrict out) {
  for (int x = 0; x < n; ++x) out[x] = static_cast<std::uint16_t>(in[x] * 0x0101u);
}

void UpsampleTwice(const cv::Mat& mask, cv::Mat& out) {
  out.create(mask.rows * 2, mask.cols * 2, CV_8UC1);
  for (int y = 0; y < mask.rows; ++y) {
    std::uint8_t* even = out.ptr<std::uint8_t>(2 * y);
    DoubleRow(mask.ptr<std::uint8_t>(y), mask.cols, reinterpret_cast<std::uint16_t*>(even));
    std::copy(even, even + out.cols, out.ptr<std::uint8_t>(2 * y + 1));
  }
}

}  // namespace

void FastSegmenter::PixelRows(int y_begin, int y_end, float l_ref, float h_ref, bool use_hue) {
  const PixelParams q{l_ref,
                      h_ref,
                      static_cast<float>(options_.a_lightness),
                      static_cast<float>(options_.b_lightness),
                      use_hue ? static_cast<float>(options_.a_hue_deg) : 360.0f,
                      use_hue ? static_cast<float>(options_.b_hue_deg) : 0.0f,
                      static_cast<float>(options_.min_saturation),
                      static_cast<float>(options_.shadow_tolerance),
                      static_cast<float>(options_.reflection_tolerance)};
  // Texture edges (normalised moment above edge_moment) are never floor.
  const float min_f = 1.0f - static_cast<float>(options_.edge_moment);
  const int levels = options_.model_bins;
  // The colour model's floor-strip filter: the same test with scaled thresholds.
  const float scale = static_cast<float>(options_.model_floor_filter_scale);
  PixelParams loose = q;
  loose.a_l *= scale;
  loose.b_l *= scale;
  loose.a_h *= scale;
  loose.b_h *= scale;
  for (int y = y_begin; y < y_end; ++y) {
    const int j = ay_.left[y];
    const RowInputs in{expanded_.ptr<float>(6 * j),
                       expanded_.ptr<float>(6 * (j + 1)),
                       ay_.weight[y],
                       planes_[0].ptr<std::uint8_t>(y),
                       planes_[1].ptr<std::uint8_t>(y),
                       planes_[2].ptr<std::uint8_t>(y),
                       size_.width};
    std::uint8_t* out = mask_.ptr<std::uint8_t>(y);
    if (options_.colour_model) {
      const ModelTests tests = y >= model_floor_y_    ? ModelTests::kStrictAndLoose
                               : y < model_top_end_y_ ? ModelTests::kStrict
                                                      : ModelTests::kBinOnly;
      ModelRow(tests, in, q, loose, min_f, levels, bins_.ptr<std::uint16_t>(y), out);
    } else {
      PaperRow(in, q, min_f, out);
    }
  }
}

Expected<cv::Mat> FastSegmenter::Segment(const cv::Mat& image, DebugImages* debug) {
  auto input = PrepareInput(image);
  if (!input) return input;
  const cv::Size working = WorkingSize(input->size(), options_);
  auto patch = ReferencePatch(working, options_);
  if (!patch) return tl::unexpected(patch.error());
  Resize(working);
  if (options_.downsample == 2 && input->cols == 2 * working.width &&
      input->rows == 2 * working.height) {
    // Split at full resolution, then average 2x2 blocks per plane (vectorised; OpenCV's
    // INTER_AREA for a factor of two computes the same rounded means).
    cv::split(*input, full_planes_);
    for (int c = 0; c < 3; ++c) {
      planes_[c].create(working, CV_8UC1);
      for (int y = 0; y < working.height; ++y) {
        HalvePlaneRow(full_planes_[c].ptr<std::uint8_t>(2 * y),
                      full_planes_[c].ptr<std::uint8_t>(2 * y + 1), working.width,
                      planes_[c].ptr<std::uint8_t>(y));
      }
    }
  } else {
    if (options_.downsample > 1) {
      cv::resize(*input, work_, working, 0, 0, cv::INTER_AREA);
    } else {
      work_ = *input;
    }
    cv::split(work_, planes_);
  }

  // Steps 1-2: statistics on the grid, normalised by the per-channel maxima.
  const int ny = static_cast<int>(ay_.nodes.size());
  Parallel(ny, [this](int b, int e, Worker& wk) { NodeRows(b, e, wk); });
  for (int c = 0; c < 3; ++c) {
    const double max_m = *std::max_element(node_m_[c].begin(), node_m_[c].end());
    const double scale = max_m > kMinMoment ? 1.0 / max_m : 0.0;
    for (double& m : node_m_[c]) m *= scale;
  }
  Parallel(ny, [this](int b, int e, Worker&) { ExpandNodeRows(b, e); });

  // Step 5: reference values from the patch (same per-pixel code as the fused pass).
  // Hue: circular mean over the patch's saturated pixels only (hue is meaningless below
  // min_saturation); with none, the hue test is off for this frame.
  double sum_l = 0.0, sum_cos = 0.0, sum_sin = 0.0;
  long n_saturated = 0;
  const float min_sat = static_cast<float>(options_.min_saturation);
  {
    const int w = size_.width;
    for (int y = patch->y; y < patch->y + patch->height; ++y) {
      const int j = ay_.left[y];
      const float t = ay_.weight[y];
      const float* top = expanded_.ptr<float>(6 * j);
      const float* bot = expanded_.ptr<float>(6 * (j + 1));
      for (int x = patch->x; x < patch->x + patch->width; ++x) {
        float v[6];
        for (int k = 0; k < 6; ++k) v[k] = top[k * w + x] + t * (bot[k * w + x] - top[k * w + x]);
        const float i_c[3] = {static_cast<float>(planes_[0].at<std::uint8_t>(y, x)),
                              static_cast<float>(planes_[1].at<std::uint8_t>(y, x)),
                              static_cast<float>(planes_[2].at<std::uint8_t>(y, x))};
        float bgr[3];
        for (int c = 0; c < 3; ++c) bgr[c] = (v[c] + (i_c[c] - v[c]) * v[3 + c]) / 255.0f;
        const Hsl p = ToHsl(bgr[0], bgr[1], bgr[2], min_sat);
        sum_l += p.l;
        if (p.low_saturation) continue;
        const double rad = p.h * CV_PI / 180.0;
        sum_cos += std::cos(rad);
        sum_sin += std::sin(rad);
        ++n_saturated;
      }
    }
  }
  const double n_patch = static_cast<double>(patch->area());
  const double n_hue = static_cast<double>(std::max(1L, n_saturated));
  double l_ref = sum_l / n_patch, mean_cos = sum_cos / n_hue, mean_sin = sum_sin / n_hue;
  bool use_hue = n_saturated > 0;
  if (options_.temporal_weight > 0.0) {
    if (have_previous_) {
      const double a = options_.temporal_weight;
      l_ref = a * previous_l_ + (1.0 - a) * l_ref;
      mean_cos = a * previous_cos_ + (1.0 - a) * mean_cos;
      mean_sin = a * previous_sin_ + (1.0 - a) * mean_sin;
      use_hue = use_hue || previous_use_hue_;
    }
    previous_use_hue_ = use_hue;
    have_previous_ = true;
    previous_l_ = l_ref;
    previous_cos_ = mean_cos;
    previous_sin_ = mean_sin;
  }
  double h_ref = std::atan2(mean_sin, mean_cos) * 180.0 / CV_PI;
  if (h_ref < 0.0) h_ref += 360.0;

  // Steps 3-4, 6-7: the fused per-pixel pass.
  mask_.create(working, CV_8UC1);
  if (options_.colour_model) {
    bins_.create(working, CV_16UC1);
    const ModelStrips strips = ModelStripsFor(working, options_);
    model_floor_y_ = strips.floor.y;
    model_top_end_y_ = strips.top.y + strips.top.height;
  }
  const float lf = static_cast<float>(l_ref), hf = static_cast<float>(h_ref);
  Parallel(working.height,
           [this, lf, hf, use_hue](int b, int e, Worker&) { PixelRows(b, e, lf, hf, use_hue); });

  if (options_.colour_model) {
    ClassifyWithColourModel(bins_, options_, mask_, model_buffers_);
  }

  // Step 8 and the profile's stages.
  cv::Mat raw;
  if (debug) raw = mask_.clone();
  const FloorColour floor_colour{&bins_, model_buffers_.lut.data()};
  PostProcess(mask_, *patch, options_, scratch_, options_.colour_model ? &floor_colour : nullptr);
  cv::Mat out;
  if (mask_.cols * 2 == input->cols && mask_.rows * 2 == input->rows) {
    UpsampleTwice(mask_, out);
  } else if (mask_.size() != input->size()) {
    cv::resize(mask_, out, input->size(), 0, 0, cv::INTER_NEAREST);
  } else {
    out = mask_.clone();
  }
  if (debug) {
    debug->raw_mask = raw;
    FillDebug(*input, *patch, lf, hf, *debug);
    debug->overlay = MakeOverlay(*input, out);
    const double s = static_cast<double>(input->cols) / working.width;
    const cv::Rect p(static_cast<int>(patch->x * s), static_cast<int>(patch->y * s),
                     static_cast<int>(patch->width * s), static_cast<int>(patch->height * s));
    cv::rectangle(debug->overlay, p, cv::Scalar(255, 128, 0), 2);
  }
  return out;
}

void FastSegmenter::FillDebug(const cv::Mat& input, const cv::Rect& patch, float l_ref, float h_ref,
                              DebugImages& debug) {
  (void)patch;
  const cv::Size s = size_;
  cv::Mat moment(s, CV_8UC1), contrast(s, CV_8UC3), t_l(s, CV_8UC1), t_h(s, CV_8UC1);
  const int w = s.width;
  for (int y = 0; y < s.height; ++y) {
    const int j = ay_.left[y];
    const float t = ay_.weight[y];
    const float* top = expanded_.ptr<float>(6 * j);
    const float* bot = expanded_.ptr<float>(6 * (j + 1));
    for (int x = 0; x < w; ++x) {
      float v[6];
      for (int k = 0; k < 6; ++k) v[k] = top[k * w + x] + t * (bot[k * w + x] - top[k * w + x]);
      cv::Vec3b& cpx = contrast.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        const float i_c = static_cast<float>(planes_[c].at<std::uint8_t>(y, x));
        cpx[c] = cv::saturate_cast<std::uint8_t>(v[c] + (i_c - v[c]) * v[3 + c]);
      }
      const float mn = (v[3] + v[4] + v[5]) / 3.0f;
      const float f = 1.0f - mn;
      moment.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(255.0f * mn);
      t_l.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(
          255.0 * (options_.a_lightness + options_.b_lightness * f));
      t_h.at<std::uint8_t>(y, x) =
          cv::saturate_cast<std::uint8_t>(options_.a_hue_deg + options_.b_hue_deg * f);
    }
  }
  auto full = [&](const cv::Mat& m, int interp) {
    if (m.size() == input.size()) return m;
    cv::Mat r;
    cv::resize(m, r, input.size(), 0, 0, interp);
    return r;
  };
  debug.moment = full(moment, cv::INTER_LINEAR);
  debug.contrast = full(contrast, cv::INTER_LINEAR);
  debug.threshold_l = full(t_l, cv::INTER_LINEAR);
  debug.threshold_h = full(t_h, cv::INTER_LINEAR);
  debug.raw_mask = full(debug.raw_mask, cv::INTER_NEAREST);
  debug.l_ref = l_ref;
  debug.h_ref_deg = h_ref;
}

}  // namespace floornav::vision::internal
