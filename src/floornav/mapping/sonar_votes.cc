#include "floornav/mapping/sonar_votes.h"

#include <algorithm>
#include <cmath>

namespace floornav::mapping {

Expected<void> Validate(const SonarVoteOptions& o) {
  if (!(o.beam_width_rad > 0 && o.beam_width_rad < kPi)) {
    return MakeError(ErrorCode::kInvalidArgument, "beam_width_rad must lie in (0, pi), got {}",
                     o.beam_width_rad);
  }
  if (!(o.min_range_m >= 0 && o.min_range_m < o.max_range_m && std::isfinite(o.max_range_m))) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "need 0 <= min_range_m < max_range_m (finite), got {} and {}", o.min_range_m,
                     o.max_range_m);
  }
  if (!(o.free_limit_m >= 0 && std::isfinite(o.free_limit_m))) {
    return MakeError(ErrorCode::kInvalidArgument, "free_limit_m must be >= 0, got {}",
                     o.free_limit_m);
  }
  if (!(o.arc_thickness_m > 0 && std::isfinite(o.arc_thickness_m))) {
    return MakeError(ErrorCode::kInvalidArgument, "arc_thickness_m must be > 0, got {}",
                     o.arc_thickness_m);
  }
  if (!(o.free_gap_m >= 0 && std::isfinite(o.free_gap_m))) {
    return MakeError(ErrorCode::kInvalidArgument, "free_gap_m must be >= 0, got {}", o.free_gap_m);
  }
  if (o.vote_weight < 1 || o.vote_weight > 16) {
    return MakeError(ErrorCode::kInvalidArgument, "vote_weight must lie in [1, 16], got {}",
                     o.vote_weight);
  }
  return {};
}

namespace {

// The cells (inclusive-exclusive) of the box around a cone of half angle `half` and length
// `reach` from the sonar: its apex, the ends of both edges, and the arc's extreme points
// where an axis direction lies inside the cone.
CellBounds WedgeCells(const VoteGrid& grid, const Pose2& T_map_sonar, double half, double reach) {
  const Point2 o = T_map_sonar.translation();
  Point2 lo = o, hi = o;
  auto add = [&](Point2 p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  };
  const double yaw = T_map_sonar.yaw_rad;
  add(o + reach * Point2{std::cos(yaw - half), std::sin(yaw - half)});
  add(o + reach * Point2{std::cos(yaw + half), std::sin(yaw + half)});
  for (int k = 0; k < 4; ++k) {
    const double axis = k * kPi / 2;
    if (std::abs(std::remainder(axis - yaw, 2 * kPi)) <= half)
      add(o + reach * Point2{std::cos(axis), std::sin(axis)});
  }
  const CellIndex a = grid.CellAt(lo), b = grid.CellAt(hi);
  return {a.x, a.y, b.x + 1, b.y + 1};
}

}  // namespace

Expected<SonarVoteStats> IntegrateSonar(const std::vector<SonarReading>& readings,
                                        const Pose2& T_map_base, const SonarVoteOptions& options,
                                        VoteGrid& grid) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  if (!IsFinite(T_map_base)) {
    return MakeError(ErrorCode::kInvalidArgument, "robot pose is not finite");
  }
  for (const auto& r : readings) {
    if (!IsFinite(r.T_base_sonar)) {
      return MakeError(ErrorCode::kInvalidArgument, "sonar mount pose is not finite");
    }
  }
  SonarVoteStats stats;
  const double res = grid.resolution_m();
  const double half = options.beam_width_rad / 2;
  const double tan_half = std::tan(half);
  const int free_delta = grid.options().vote_free * options.vote_weight;
  const int occ_delta = -grid.options().vote_occupied * options.vote_weight;
  for (const auto& reading : readings) {
    const bool echo = std::isfinite(reading.range_m) && reading.range_m >= options.min_range_m &&
                      reading.range_m < options.max_range_m;
    if (std::isfinite(reading.range_m) && reading.range_m < options.min_range_m) continue;
    const double range = echo ? reading.range_m : options.max_range_m;
    const double free_to =
        std::min(echo ? range - options.arc_thickness_m / 2 - options.free_gap_m : range,
                 options.free_limit_m);
    const bool vote_arc = echo && options.vote_echo;
    const double reach = vote_arc ? range + options.arc_thickness_m / 2 : free_to;
    if (reach <= 0) continue;
    const Pose2 T_map_sonar = T_map_base * reading.T_base_sonar;
    const Pose2 T_sonar_map = Inverse(T_map_sonar);
    const CellBounds box = WedgeCells(grid, T_map_sonar, half, reach + res);
    for (int cy = box.min_y; cy < box.max_y; ++cy) {
      for (int cx = box.min_x; cx < box.max_x; ++cx) {
        const Point2 p = T_sonar_map * grid.CellCenter({cx, cy});
        // Inside the cone: |atan2(y, x)| <= half with half < pi/2.
        if (p.x < 0 || std::abs(p.y) > p.x * tan_half) continue;
        const double d = Norm(p);
        if (d > reach + res / 2) continue;
        if (vote_arc && std::abs(d - range) <= options.arc_thickness_m / 2 + res / 2) {
          grid.AddVote(CellIndex{cx, cy}, occ_delta);
          ++stats.occupied_cells;
        } else if (d < free_to) {
          grid.AddVote(CellIndex{cx, cy}, free_delta);
          ++stats.free_cells;
        }
      }
    }
  }
  return stats;
}

}  // namespace floornav::mapping
