// The explorer's views ("frontier" strategy): ranking the views of the frontiers, the looks that
// drop a frontier cell, and the reasons an exploration ends.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "floornav/nav/explorer.h"
#include "floornav/nav/grid_tools.h"

namespace floornav::nav {

using mapping::CellIndex;
using mapping::CellState;

namespace {

// Unknown cells this close to the robot count as passable: the camera sees the floor from
// 0.65 m ahead, so the robot's own surroundings are often not mapped yet.
constexpr double kNearRobotM = 0.6;

// A world-anchored cell (cells of every map the live grid composes are aligned).
std::int64_t CellKey(Point2 p, double resolution_m) {
  const auto ix = static_cast<std::int64_t>(std::floor(p.x / resolution_m));
  const auto iy = static_cast<std::int64_t>(std::floor(p.y / resolution_m));
  return (ix << 32) ^ (iy & 0xffffffff);
}

Point2 KeyCentre(std::int64_t key, double resolution_m) {
  const auto iy = static_cast<std::int32_t>(static_cast<std::uint32_t>(key & 0xffffffff));
  const auto ix = static_cast<std::int32_t>(key >> 32);
  return {(ix + 0.5) * resolution_m, (iy + 0.5) * resolution_m};
}

// Where the robot can go: the cells it can stand on and the path length to each.
struct Reach {
  std::vector<std::uint8_t> standable;  // free, stand_m from every obstacle
  DistanceField field;  // over free cells pass_m from every obstacle (and unknown near the robot)
};

// Per cell of `map`, the distance (m) to the nearest cell flagged in `mask`; large where none.
cv::Mat DistanceToMask(const mapping::OccupancyGrid& map, const std::vector<std::uint8_t>& mask) {
  cv::Mat src(map.height(), map.width(), CV_8UC1, cv::Scalar(255));
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x)
      if (mask[CellOffset(map.geometry(), CellIndex{x, y})]) src.at<std::uint8_t>(y, x) = 0;
  cv::Mat dist;
  cv::distanceTransform(src, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  dist *= map.resolution_m();
  return dist;
}

Reach ComputeReach(const mapping::OccupancyGrid& map, const ViewReach& clearance, Point2 robot) {
  const auto& g = map.geometry();
  std::vector<std::uint8_t> occupied(map.cells().size(), 0);
  for (std::size_t i = 0; i < occupied.size(); ++i)
    occupied[i] = map.cells()[i] == CellState::kOccupied;
  const cv::Mat to_obstacle = DistanceToMask(map, occupied);
  Reach r;
  r.standable.assign(map.cells().size(), 0);
  std::vector<std::uint8_t> passable(map.cells().size(), 0);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const std::size_t i = CellOffset(g, CellIndex{x, y});
      const CellState s = map.cells()[i];
      const float room = to_obstacle.at<float>(y, x);
      if (s == CellState::kOccupied || room < clearance.pass_m) continue;
      r.standable[i] = s == CellState::kFree && room >= clearance.stand_m;
      passable[i] = s == CellState::kFree || Distance(g.CellCenter({x, y}), robot) < kNearRobotM;
    }
  r.field = ComputeDistanceField(g, passable, robot);
  return r;
}

// The largest area a view can map: the whole footprint unknown.
double FootprintArea(const ViewFootprint& fp) {
  double area = 0.0;
  for (const auto& ray : fp.rays)
    area += 0.5 * (ray.far_m * ray.far_m - ray.near_m * ray.near_m) * fp.ray_step_rad;
  return area;
}

}  // namespace

std::string ExploreEnd::Describe() const {
  if (frontiers == 0) return "no frontier left";
  return fmt::format(
      "no frontier left that a reachable viewpoint can see ({} dropped: {} not mapped from {} "
      "views, {} with no reachable viewpoint in the camera's range, {} too small or hidden)",
      frontiers, dropped, view_tries, out_of_view, too_little);
}

ExploreEnd ExploreEnd::Count(const std::vector<FrontierFate>& fates, int view_tries) {
  ExploreEnd end;
  end.view_tries = view_tries;
  for (const FrontierFate fate : fates) {
    ++end.frontiers;
    end.dropped += fate == FrontierFate::kDropped;
    end.out_of_view += fate == FrontierFate::kOutOfView;
    end.too_little += fate == FrontierFate::kTooLittle;
  }
  return end;
}

bool Explorer::DroppedAt(Point2 p, double resolution_m) const {
  const auto it = failed_looks_.find(CellKey(p, resolution_m));
  return it != failed_looks_.end() && it->second >= options_.view_tries;
}

std::vector<std::uint8_t> Explorer::DroppedMask(const mapping::OccupancyGrid& map) const {
  std::vector<std::uint8_t> mask(map.cells().size(), 0);
  const double res = map.resolution_m();
  for (const auto& [key, looks] : failed_looks_) {
    if (looks < options_.view_tries) continue;
    const CellIndex c = map.geometry().CellAt(KeyCentre(key, res));
    if (map.geometry().Contains(c)) mask[CellOffset(map.geometry(), c)] = 1;
  }
  return mask;
}

int Explorer::DroppedCells() const {
  return static_cast<int>(std::count_if(failed_looks_.begin(), failed_looks_.end(),
                                        [&](auto& e) { return e.second >= options_.view_tries; }));
}

bool Explorer::GiveUpStuckView() {
  if (paper_ || stuck_views_ >= options_.stuck_views) return false;
  ++stuck_views_;
  if (current_) ViewUnreachable(current_->pose);
  current_.reset();
  look_until_.reset();
  return true;
}

bool Explorer::Tried(Point2 place, double heading) const {
  const double heading_step = 2 * kPi / options_.headings;
  for (Point2 u : unreachable_)
    if (Distance(u, place) < options_.tried_radius_m) return true;
  for (const Pose2& t : tried_)
    if (Distance(t.translation(), place) < options_.tried_radius_m &&
        std::abs(AngleDifference(t.yaw_rad, heading)) < heading_step)
      return true;
  return false;
}

std::vector<ExploreView> Explorer::RankViews(const mapping::OccupancyGrid& map,
                                             const ViewReach& clearance, const Pose2& robot,
                                             int max_views) const {
  const auto& g = map.geometry();
  if (g.width <= 0 || g.height <= 0 || footprint_.rays.empty()) return {};
  const double res = g.resolution_m;
  const Reach reach = ComputeReach(map, clearance, robot.translation());
  std::vector<std::uint8_t> frontier(map.cells().size(), 0);
  for (const Frontier& f : FindFrontiers(map, options_.min_frontier_cells))
    for (Point2 c : f.cells) frontier[CellOffset(map.geometry(), g.CellAt(c))] = 1;
  const cv::Mat to_frontier = DistanceToMask(map, frontier);

  // Candidates: lattice cells the robot can stand on and reach, in view range of a frontier,
  // nearest first; the robot's own place first of all.
  struct Candidate {
    double path_m;
    Point2 place;
  };
  std::vector<Candidate> candidates = {{0.0, robot.translation()}};
  const long stride = std::max(1L, std::lround(options_.viewpoint_spacing_m / res));
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const std::size_t i = CellOffset(map.geometry(), CellIndex{x, y});
      if (!reach.standable[i] || !std::isfinite(reach.field.metres[i])) continue;
      if (to_frontier.at<float>(y, x) > footprint_.far_m) continue;
      const Point2 c = g.CellCenter({x, y});
      const long ix = static_cast<long>(std::floor(c.x / res));
      const long iy = static_cast<long>(std::floor(c.y / res));
      if (((ix % stride) + stride) % stride != 0 || ((iy % stride) + stride) % stride != 0)
        continue;
      candidates.push_back({reach.field.metres[i], c});
    }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.path_m < b.path_m; });

  const std::vector<std::uint8_t> dropped = DroppedMask(map);
  const ViewCounter counter(map, footprint_, dropped,
                            [this, res](Point2 p) { return DroppedAt(p, res); });
  const double max_area = FootprintArea(footprint_);
  std::vector<ExploreView> views;
  double best_score = 0.0;
  for (const Candidate& c : candidates) {
    // No view from here or farther can beat the best one any more.
    if (max_area / (c.path_m + options_.view_cost_m) <= best_score) break;
    const std::vector<double> areas = counter.UnknownAreaAllRound(c.place, options_.headings);
    const double arrival =
        c.path_m < 0.3 ? robot.yaw_rad : std::atan2(c.place.y - robot.y, c.place.x - robot.x);
    std::optional<ExploreView> best;
    for (int k = 0; k < options_.headings; ++k) {
      const double heading = 2 * kPi * k / options_.headings;
      if (areas[k] < options_.min_gain_m2 || Tried(c.place, heading)) continue;
      const double cost =
          c.path_m + options_.view_cost_m +
          options_.turn_cost_m_per_rad * std::abs(AngleDifference(heading, arrival));
      const double score = areas[k] / cost;
      if (!best || score > best->score)
        best = ExploreView{Pose2{c.place.x, c.place.y, heading}, areas[k], c.path_m, score};
    }
    if (!best) continue;
    best_score = std::max(best_score, best->score);
    views.push_back(*best);
  }
  std::stable_sort(views.begin(), views.end(),
                   [](const ExploreView& a, const ExploreView& b) { return a.score > b.score; });
  std::vector<ExploreView> ranked;
  for (const ExploreView& v : views) {
    if (static_cast<int>(ranked.size()) >= max_views) break;
    const bool near_ranked = std::any_of(ranked.begin(), ranked.end(), [&](const ExploreView& r) {
      return Distance(r.pose.translation(), v.pose.translation()) < options_.tried_radius_m;
    });
    if (!near_ranked) ranked.push_back(v);
  }
  return ranked;
}

double Explorer::ViewGain(const mapping::OccupancyGrid& map, const Pose2& view) const {
  const double res = map.resolution_m();
  const std::vector<std::uint8_t> dropped = DroppedMask(map);
  const ViewCounter counter(map, footprint_, dropped,
                            [this, res](Point2 p) { return DroppedAt(p, res); });
  return counter.UnknownArea(view);
}

void Explorer::ViewLooked(const mapping::OccupancyGrid& map, const Pose2& view) {
  tried_.push_back(view);
  const ViewCounter counter(map, footprint_, {}, {});
  for (Point2 c : counter.UnknownCells(view)) ++failed_looks_[CellKey(c, map.resolution_m())];
}

bool Explorer::AllDropped(const mapping::OccupancyGrid& map, const Frontier& frontier) const {
  const auto& g = map.geometry();
  const double res = g.resolution_m;
  const auto dropped_unknown = [&](int x, int y) {
    const CellIndex c{x, y};
    if (!g.Contains(c)) return DroppedAt(g.CellCenter(c), res);
    return map.at(c) != CellState::kUnknown || DroppedAt(g.CellCenter(c), res);
  };
  bool all_dropped = true;
  for (Point2 p : frontier.cells) {
    const CellIndex c = g.CellAt(p);
    all_dropped = all_dropped && dropped_unknown(c.x + 1, c.y) && dropped_unknown(c.x - 1, c.y) &&
                  dropped_unknown(c.x, c.y + 1) && dropped_unknown(c.x, c.y - 1);
  }
  return all_dropped;
}

std::vector<FrontierFate> Explorer::FrontierFates(const mapping::OccupancyGrid& map,
                                                  const ViewReach& clearance, const Pose2& robot,
                                                  const std::vector<Frontier>& frontiers) const {
  std::vector<FrontierFate> fates;
  const auto& g = map.geometry();
  if (g.width <= 0 || g.height <= 0) return fates;
  const Reach reach = ComputeReach(map, clearance, robot.translation());
  std::vector<std::uint8_t> viewpoint(map.cells().size(), 0);
  for (std::size_t i = 0; i < viewpoint.size(); ++i)
    viewpoint[i] = reach.standable[i] && std::isfinite(reach.field.metres[i]);
  const cv::Mat to_viewpoint = DistanceToMask(map, viewpoint);
  fates.reserve(frontiers.size());
  for (const Frontier& f : frontiers) {
    bool in_view = false;
    for (Point2 p : f.cells) {
      const CellIndex c = g.CellAt(p);
      in_view = in_view || to_viewpoint.at<float>(c.y, c.x) <= footprint_.far_m;
    }
    if (AllDropped(map, f))
      fates.push_back(FrontierFate::kDropped);
    else if (!in_view)
      fates.push_back(FrontierFate::kOutOfView);
    else
      fates.push_back(FrontierFate::kTooLittle);
  }
  return fates;
}

ExploreEnd Explorer::Remaining(const mapping::OccupancyGrid& map, const ViewReach& clearance,
                               const Pose2& robot) const {
  const std::vector<Frontier> frontiers = FindFrontiers(map, options_.min_frontier_cells);
  return ExploreEnd::Count(FrontierFates(map, clearance, robot, frontiers), options_.view_tries);
}

}  // namespace floornav::nav
