// The explorer's picture for the operator (ExplorePicture): the frontier clusters sampled within
// the caps, their fates, the viewpoints given up and the view chosen.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "floornav/core/check.h"
#include "floornav/nav/explorer.h"

namespace floornav::nav {

namespace {

// The cells of `frontier` inside the footprint seen from `view`: within the near and far range of
// the ray nearest in bearing (half a ray step at most).
int CellsInFootprint(const Frontier& frontier, const ViewFootprint& footprint, const Pose2& view) {
  if (footprint.rays.empty() || footprint.ray_step_rad <= 0) return 0;
  int inside = 0;
  for (Point2 p : frontier.cells) {
    const Point2 d = p - view.translation();
    const double range = Norm(d);
    const double bearing = AngleDifference(std::atan2(d.y, d.x), view.yaw_rad);
    const auto it = std::lower_bound(
        footprint.rays.begin(), footprint.rays.end(), bearing - 0.5 * footprint.ray_step_rad,
        [](const ViewFootprint::Ray& r, double a) { return r.angle_rad < a; });
    if (it == footprint.rays.end() ||
        std::abs(it->angle_rad - bearing) > 0.5 * footprint.ray_step_rad + 1e-9)
      continue;
    inside += range >= it->near_m && range <= it->far_m;
  }
  return inside;
}

// At most `cap` of `cells`, evenly strided from the first.
std::vector<Point2> Sample(const std::vector<Point2>& cells, std::size_t cap) {
  if (cells.size() <= cap) return cells;
  std::vector<Point2> out;
  out.reserve(cap);
  for (std::size_t k = 0; k < cap; ++k) out.push_back(cells[k * cells.size() / cap]);
  return out;
}

// The outline of `footprint` seen from `view`: far ends of at most `rays` rays (evenly strided,
// the last kept), then their near ends in reverse.
std::vector<Point2> Outline(const ViewFootprint& footprint, const Pose2& view, std::size_t rays) {
  const std::size_t n = footprint.rays.size();
  if (n == 0 || rays == 0) return {};
  std::vector<std::size_t> picked;
  for (std::size_t k = 0; k < std::min(n, rays); ++k)
    picked.push_back(n <= rays || rays < 2 ? k : k * (n - 1) / (rays - 1));
  std::vector<Point2> outline;
  outline.reserve(2 * picked.size());
  const auto at = [&](const ViewFootprint::Ray& r, double range) {
    return view * Point2{range * std::cos(r.angle_rad), range * std::sin(r.angle_rad)};
  };
  for (std::size_t i : picked) outline.push_back(at(footprint.rays[i], footprint.rays[i].far_m));
  for (auto it = picked.rbegin(); it != picked.rend(); ++it)
    outline.push_back(at(footprint.rays[*it], footprint.rays[*it].near_m));
  return outline;
}

}  // namespace

const char* ToString(FrontierFate fate) {
  switch (fate) {
    case FrontierFate::kOpen:
      return "open";
    case FrontierFate::kDropped:
      return "dropped";
    case FrontierFate::kOutOfView:
      return "out_of_view";
    case FrontierFate::kTooLittle:
      return "too_little";
  }
  return "open";
}

ExplorePicture Explorer::Picture(const mapping::OccupancyGrid& map,
                                 const std::vector<Frontier>& frontiers,
                                 const std::vector<FrontierFate>& fates) const {
  FLOORNAV_CHECK(fates.empty() || fates.size() == frontiers.size());
  ExplorePicture pic;
  pic.cell_m = map.resolution_m();
  pic.frontiers_total = static_cast<int>(frontiers.size());
  // The largest clusters first (ties in the order found), within kMaxFrontiers.
  std::vector<std::size_t> order(frontiers.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return frontiers[a].size_cells > frontiers[b].size_cells;
  });
  if (order.size() > ExplorePicture::kMaxFrontiers) order.resize(ExplorePicture::kMaxFrontiers);
  const std::size_t per_cluster = order.empty()
                                      ? 0
                                      : std::max(ExplorePicture::kMinCellsPerFrontier,
                                                 ExplorePicture::kMaxCells / order.size());

  int best_inside = 0;
  for (const std::size_t i : order) {
    const Frontier& f = frontiers[i];
    PictureFrontier pf;
    pf.centroid = f.centroid;
    pf.size_cells = f.size_cells;
    pf.cells = Sample(f.cells, per_cluster);
    if (!fates.empty())
      pf.fate = fates[i];
    else if (!failed_looks_.empty() && AllDropped(map, f))
      pf.fate = FrontierFate::kDropped;
    if (current_ && pf.fate == FrontierFate::kOpen) {
      const int inside = CellsInFootprint(f, footprint_, current_->pose);
      if (inside > best_inside) {
        best_inside = inside;
        pic.view_frontier = static_cast<int>(pic.frontiers.size());
      }
    }
    pic.frontiers.push_back(std::move(pf));
  }
  const std::size_t skip = unreachable_.size() > ExplorePicture::kMaxUnreachable
                               ? unreachable_.size() - ExplorePicture::kMaxUnreachable
                               : 0;
  pic.unreachable.assign(unreachable_.begin() + static_cast<std::ptrdiff_t>(skip),
                         unreachable_.end());
  pic.view = current_;
  if (current_)
    pic.view_outline = Outline(footprint_, current_->pose, ExplorePicture::kOutlineRays);
  return pic;
}

}  // namespace floornav::nav
