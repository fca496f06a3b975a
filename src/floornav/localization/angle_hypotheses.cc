// Step 3a of map matching (paper eq. 12): every pair of a local and a global corner with
// similar amplitudes votes for the pose that lays one on the other; the votes are summed
// Gaussians in (x, y, yaw), and their distinct maxima (each moved by one mean-shift step) go
// to verification.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "floornav/localization/internal/match_steps.h"

namespace floornav::localization::internal {
namespace {

// A pose hypothesis, stored as where the local map's reference point (the centroid of its
// segments) lands in the global map and the yaw: origin-independent coordinates.
struct Hypothesis {
  double x, y, yaw, weight;
  double density = 0;
};

// Open-addressing table from a 64-bit bin key to a range of a sorted array.
class BinTable {
 public:
  explicit BinTable(std::size_t n) {
    std::size_t cap = 16;
    while (cap < 2 * n + 1) cap <<= 1;
    keys_.assign(cap, kEmpty);
    ranges_.assign(cap, {0, 0});
    mask_ = cap - 1;
  }
  void Insert(std::uint64_t key, int begin, int end) {
    std::size_t i = Hash(key) & mask_;
    while (keys_[i] != kEmpty) i = (i + 1) & mask_;
    keys_[i] = key;
    ranges_[i] = {begin, end};
  }
  const std::pair<int, int>* Find(std::uint64_t key) const {
    std::size_t i = Hash(key) & mask_;
    while (keys_[i] != kEmpty) {
      if (keys_[i] == key) return &ranges_[i];
      i = (i + 1) & mask_;
    }
    return nullptr;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  static std::size_t Hash(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<std::size_t>(k);
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::pair<int, int>> ranges_;
  std::size_t mask_ = 0;
};

std::uint64_t BinKey(int ix, int iy, int it) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix) & 0x1fffff) << 42) |
         (static_cast<std::uint64_t>(static_cast<std::uint32_t>(iy) & 0x1fffff) << 21) |
         (static_cast<std::uint64_t>(static_cast<std::uint32_t>(it) & 0x1fffff));
}

// The hypotheses in bins of 3 sigma (2 per axis visited): a sorted array of (bin, hypothesis)
// and a table from each bin to its range.
class HypothesisBins {
 public:
  HypothesisBins(const std::vector<Hypothesis>& hyps, const LocalizerOptions& o)
      : hyps_(hyps),
        sxy_(o.sigma_xy_m),
        sth_(DegToRad(o.sigma_theta_deg)),
        bxy_(3 * sxy_),
        n_theta_(std::max(1, static_cast<int>(std::floor(2 * kPi / (3 * sth_))))),
        bth_(2 * kPi / n_theta_),
        binned_(hyps.size()),
        table_(hyps.size()),
        inv2sxy_(1.0 / (2 * sxy_ * sxy_)),
        inv2sth_(1.0 / (2 * sth_ * sth_)) {
    for (std::size_t i = 0; i < hyps_.size(); ++i) {
      int ix, iy, it;
      double fx, fy, ft;
      BinOf(hyps_[i], ix, iy, it, fx, fy, ft);
      binned_[i] = {BinKey(ix, iy, it), static_cast<int>(i)};
    }
    std::sort(binned_.begin(), binned_.end(),
              [](const Binned& a, const Binned& b) { return a.key < b.key; });
    for (std::size_t i = 0; i < binned_.size();) {
      std::size_t j = i;
      while (j < binned_.size() && binned_[j].key == binned_[i].key) ++j;
      table_.Insert(binned_[i].key, static_cast<int>(i), static_cast<int>(j));
      i = j;
    }
  }

  // Visits the hypotheses near h (its bin and the nearer neighbour bin along each axis).
  template <class Fn>
  void ForNeighbours(const Hypothesis& h, Fn&& fn) const {
    int ix, iy, it;
    double fx, fy, ft;
    BinOf(h, ix, iy, it, fx, fy, ft);
    const int ox = fx < 0.5 ? -1 : 1, oy = fy < 0.5 ? -1 : 1, ot = ft < 0.5 ? -1 : 1;
    for (int a = 0; a < 2; ++a) {
      for (int b = 0; b < 2; ++b) {
        for (int c = 0; c < (n_theta_ > 1 ? 2 : 1); ++c) {
          const int tt = ((it + c * ot) % n_theta_ + n_theta_) % n_theta_;
          const auto* range = table_.Find(BinKey(ix + a * ox, iy + b * oy, tt));
          if (!range) continue;
          for (int k = range->first; k < range->second; ++k) fn(hyps_[binned_[k].index]);
        }
      }
    }
  }
  // The Gaussian weight of q seen from h (dt: the yaw difference).
  double Weight(const Hypothesis& q, const Hypothesis& h, double dt) const {
    const double dx = q.x - h.x, dy = q.y - h.y;
    return q.weight * std::exp(-(dx * dx + dy * dy) * inv2sxy_ - dt * dt * inv2sth_);
  }

 private:
  struct Binned {
    std::uint64_t key;
    int index;
  };
  void BinOf(const Hypothesis& h, int& ix, int& iy, int& it, double& fx, double& fy,
             double& ft) const {
    const double gx = h.x / bxy_, gy = h.y / bxy_, gt = (h.yaw + kPi) / bth_;
    ix = static_cast<int>(std::floor(gx));
    iy = static_cast<int>(std::floor(gy));
    it = static_cast<int>(std::floor(gt)) % n_theta_;
    if (it < 0) it += n_theta_;
    fx = gx - std::floor(gx);
    fy = gy - std::floor(gy);
    ft = gt - std::floor(gt);
  }

  const std::vector<Hypothesis>& hyps_;
  double sxy_, sth_, bxy_;
  int n_theta_;
  double bth_;
  std::vector<Binned> binned_;
  BinTable table_;
  double inv2sxy_, inv2sth_;
};

// The summed Gaussians of every hypothesis's neighbours, at each hypothesis.
void ComputeDensities(const HypothesisBins& bins, std::vector<Hypothesis>* hyps) {
  for (Hypothesis& h : *hyps) {
    double sum = 0;
    bins.ForNeighbours(h, [&](const Hypothesis& q) {
      const double dt = AngleDifference(q.yaw, h.yaw);
      sum += bins.Weight(q, h, dt);
    });
    h.density = sum;
  }
}

// One mean-shift step from h: the weighted mean of its neighbours (h itself when they weigh
// nothing).
void MeanShift(const HypothesisBins& bins, const Hypothesis& h, double* x, double* y, double* yaw) {
  double wsum = 0, mx = 0, my = 0, mc = 0, ms = 0;
  bins.ForNeighbours(h, [&](const Hypothesis& q) {
    const double dt = AngleDifference(q.yaw, h.yaw);
    const double w = bins.Weight(q, h, dt);
    wsum += w;
    mx += w * q.x;
    my += w * q.y;
    mc += w * std::cos(dt);
    ms += w * std::sin(dt);
  });
  *x = h.x;
  *y = h.y;
  *yaw = h.yaw;
  if (wsum > 0) {
    *x = mx / wsum;
    *y = my / wsum;
    *yaw = NormalizeAngle(h.yaw + std::atan2(ms, mc));
  }
}

// Prescreen (our addition): the densest `count` hypotheses of `order` are re-ranked by density
// times a quick, forgiving agreement check on a few dozen local wall points, so that a true pose
// supported by a single well-matched corner is not crowded out by chance coincidences of
// angles.
void Prescreen(const std::vector<Hypothesis>& hyps, const std::vector<Point2>& surface, Point2 ref,
               std::size_t count, const mapping::GridGeometry& geometry,
               const std::vector<std::uint8_t>& wall_distance,
               const std::vector<mapping::CellState>& cells, double third_m,
               std::vector<int>* order) {
  const std::size_t m = std::min(order->size(), count);
  const std::size_t stride = std::max<std::size_t>(1, surface.size() / 48);
  std::vector<Point2> probe;
  for (std::size_t i = 0; i < surface.size(); i += stride) probe.push_back(surface[i]);
  std::vector<double> rank(hyps.size(), 0.0);
  for (std::size_t k = 0; k < m; ++k) {
    const Hypothesis& h = hyps[(*order)[k]];
    const double c = std::cos(h.yaw), sn = std::sin(h.yaw);
    const Pose2 T{h.x - (c * ref.x - sn * ref.y), h.y - (sn * ref.x + c * ref.y), h.yaw};
    double sum = 0;
    for (Point2 p : probe) {
      const auto cell = geometry.WorldToCell(T * p);
      if (!cell) continue;
      const std::size_t i = static_cast<std::size_t>(cell->y) * geometry.width + cell->x;
      const double d = wall_distance[i] * third_m;
      if (d <= 0.3) {
        sum += 1;
      } else if (d > 0.5 && cells[i] == mapping::CellState::kFree) {
        sum -= 1;
      }
    }
    rank[(*order)[k]] = h.density * (0.05 + std::max(0.0, sum / probe.size()));
  }
  std::sort(order->begin(), order->begin() + static_cast<std::ptrdiff_t>(m),
            [&](int a, int b) { return rank[a] > rank[b]; });
}

}  // namespace

std::optional<std::vector<Peak>> AnglePeaks(const GlobalView& g, const MatchQuery& q,
                                            const LocalizerOptions& o, LocalizationResult* result) {
  const SearchWindow* prior = q.prior;
  std::vector<Hypothesis> hyps;
  hyps.reserve(q.angles.size() * g.angles.size() / 2 + 16);
  for (const Angle& la : q.angles) {
    for (const Angle& ga : g.angles) {
      const double damp = std::abs(la.amplitude_deg - ga.amplitude_deg);
      if (damp > o.max_amplitude_difference_deg) continue;
      const double yaw = NormalizeAngle(ga.orientation_rad - la.orientation_rad);
      const double c = std::cos(yaw), s = std::sin(yaw);
      // Where ref lands: ga.vertex + R * (ref - la.vertex).
      const Point2 d = q.ref - la.vertex;
      const double x = ga.vertex.x + c * d.x - s * d.y;
      const double y = ga.vertex.y + s * d.x + c * d.y;
      if (prior) {
        if (std::hypot(x - q.prior_ref.x, y - q.prior_ref.y) > prior->radius_m) continue;
        if (std::abs(AngleDifference(yaw, prior->pose.yaw_rad)) > prior->yaw_rad) continue;
      }
      hyps.push_back({x, y, yaw, o.vote_height * std::exp(-damp / o.amplitude_scale_deg)});
    }
  }
  result->hypotheses = static_cast<std::int64_t>(hyps.size());
  if (hyps.empty()) {
    result->reason = "no pair of local and global corners agrees";
    return std::nullopt;
  }
  const HypothesisBins bins(hyps, o);
  ComputeDensities(bins, &hyps);
  // Maxima: best hypotheses, mutually distinct, each moved to its local weighted mean.
  std::vector<int> order(hyps.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return hyps[a].density > hyps[b].density; });
  if (o.prescreen_hypotheses > 0 && !q.surface.empty()) {
    Prescreen(hyps, q.surface, q.ref, static_cast<std::size_t>(o.prescreen_hypotheses), g.geometry,
              g.wall_distance, g.cells, g.resolution_m / 3.0, &order);
  }
  std::vector<Peak> peaks;
  for (int idx : order) {
    if (static_cast<int>(peaks.size()) >= o.top_candidates) break;
    const Hypothesis& h = hyps[idx];
    bool dup = false;
    for (const Peak& p : peaks) {
      if (SamePose(o, p.x, p.y, p.yaw, h.x, h.y, h.yaw)) {
        dup = true;
        break;
      }
    }
    if (dup) continue;
    Peak p{h.x, h.y, h.yaw, h.density};
    MeanShift(bins, h, &p.x, &p.y, &p.yaw);
    peaks.push_back(p);
  }
  return peaks;
}

}  // namespace floornav::localization::internal
