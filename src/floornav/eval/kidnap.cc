#include "floornav/eval/kidnap.h"

#include <algorithm>

namespace floornav::eval {

bool NearPersonLoop(const sim::World& world, Point2 p, double clearance_m) {
  for (const auto& person : world.people) {
    const auto& w = person.waypoints;
    for (std::size_t k = 0; k < w.size(); ++k) {
      const Point2 a = w[k], b = w[(k + 1) % w.size()];
      const Point2 d = b - a;
      const double len2 = SquaredNorm(d);
      const double t = len2 > 0 ? std::clamp(Dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
      if (Distance(p, a + t * d) < person.radius_m + clearance_m) return true;
    }
  }
  return false;
}

namespace {

// Free and clear for the robot at pose in the true map, away from the people's loops.
bool ClearPlace(const GroundTruth& truth, sim::Simulator& sim, const Pose2& pose) {
  const Point2 p = pose.translation();
  return truth.Free(p) && !truth.planner.CSpace().IsBlocked(p) &&
         !NearPersonLoop(sim.world(), p, 0.9) && !sim.FootprintCollides(pose);
}

}  // namespace

std::optional<KidnapChoice> PickRandomKidnapPose(std::mt19937_64& rng, const GroundTruth& truth,
                                                 const mapping::OccupancyGrid& built, Point2 from,
                                                 sim::Simulator& sim, double range_m) {
  const auto& g = truth.grid.geometry();
  std::uniform_int_distribution<int> ux(0, std::max(0, g.width - 1));
  std::uniform_int_distribution<int> uy(0, std::max(0, g.height - 1));
  std::uniform_real_distribution<double> uyaw(-kPi, kPi);
  constexpr int kMaxPlanned = 20;  // candidates whose reachability is checked, per tier
  for (double min_d : {3.0, 2.0, 1.0}) {
    int planned = 0;
    for (int i = 0; i < 20000 && planned < kMaxPlanned; ++i) {
      const Point2 p = g.CellCenter({ux(rng), uy(rng)});
      if (Distance(p, from) < min_d) continue;
      const Pose2 pose{p.x, p.y, uyaw(rng)};
      if (!ClearPlace(truth, sim, pose)) continue;
      ++planned;
      if (!truth.CheckGoal(p, "kidnapping spot", from)) continue;
      return KidnapChoice{pose, CoverageFrom(truth, built, p, range_m)};
    }
  }
  return std::nullopt;
}

std::optional<KidnapChoice> PickKidnapPose(std::mt19937_64& rng, const GroundTruth& truth,
                                           const mapping::OccupancyGrid& built, Point2 from,
                                           sim::Simulator& sim, double range_m) {
  const auto& g = truth.grid.geometry();
  std::uniform_int_distribution<int> ux(0, std::max(0, g.width - 1));
  std::uniform_int_distribution<int> uy(0, std::max(0, g.height - 1));
  std::uniform_real_distribution<double> uyaw(-kPi, kPi);
  constexpr double kMinWallCoverage = 0.7, kMinFreeCoverage = 0.7;
  constexpr double kMinWallRays = 0.4;  // of the rays hit a wall within range
  for (double min_d : {3.0, 2.0, 1.0}) {
    std::optional<KidnapChoice> best;
    double best_score = -1.0;
    int examined = 0;
    for (int i = 0; i < 20000 && examined < 300; ++i) {
      const Point2 p = g.CellCenter({ux(rng), uy(rng)});
      if (Distance(p, from) < min_d) continue;
      if (!truth.Free(p)) continue;
      if (truth.planner.CSpace().IsBlocked(p)) continue;
      if (built.StateAt(p) != mapping::CellState::kFree) continue;
      if (NearPersonLoop(sim.world(), p, 0.9)) continue;
      const Pose2 pose{p.x, p.y, uyaw(rng)};
      if (sim.FootprintCollides(pose)) continue;
      ++examined;
      const MappedCoverage c = CoverageFrom(truth, built, p, range_m);
      if (c.wall_rays < kMinWallRays * c.rays) continue;
      if (c.walls < kMinWallCoverage || c.free < kMinFreeCoverage) continue;
      const double score = std::min(c.walls, c.free);
      if (score > best_score) {
        best_score = score;
        best = KidnapChoice{pose, c};
      }
    }
    if (best) return best;
  }
  return std::nullopt;
}

}  // namespace floornav::eval
