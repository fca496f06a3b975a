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

// Random cell centres of the true map and random headings, as both choices draw them.
class PlaceDraws {
 public:
  explicit PlaceDraws(const mapping::GridGeometry& g)
      : g_(g),
        ux_(0, std::max(0, g.width - 1)),
        uy_(0, std::max(0, g.height - 1)),
        uyaw_(-kPi, kPi) {}
  Point2 Cell(std::mt19937_64& rng) { return g_.CellCenter({ux_(rng), uy_(rng)}); }
  double Yaw(std::mt19937_64& rng) { return uyaw_(rng); }

 private:
  const mapping::GridGeometry& g_;
  std::uniform_int_distribution<int> ux_, uy_;
  std::uniform_real_distribution<double> uyaw_;
};

// The robot's centre may stand at p: free and outside the grown obstacles in the true map,
// away from the walking people's loops.
bool ClearPoint(const GroundTruth& truth, const sim::Simulator& sim, Point2 p) {
  return truth.Free(p) && !truth.planner.CSpace().IsBlocked(p) &&
         !NearPersonLoop(sim.world(), p, 0.9);
}

}  // namespace

std::optional<KidnapChoice> PickRandomKidnapPose(std::mt19937_64& rng, const GroundTruth& truth,
                                                 const mapping::OccupancyGrid& built, Point2 from,
                                                 sim::Simulator& sim, double range_m) {
  PlaceDraws draw(truth.grid.geometry());
  constexpr int kMaxPlanned = 20;  // candidates whose reachability is checked, per tier
  for (double min_d : {3.0, 2.0, 1.0}) {
    int planned = 0;
    for (int i = 0; i < 20000 && planned < kMaxPlanned; ++i) {
      const Point2 p = draw.Cell(rng);
      if (Distance(p, from) < min_d) continue;
      const Pose2 pose{p.x, p.y, draw.Yaw(rng)};
      if (!ClearPoint(truth, sim, p) || sim.FootprintCollides(pose)) continue;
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
  PlaceDraws draw(truth.grid.geometry());
  constexpr double kMinWallCoverage = 0.7, kMinFreeCoverage = 0.7;
  constexpr double kMinWallRays = 0.4;  // of the rays hit a wall within range
  for (double min_d : {3.0, 2.0, 1.0}) {
    std::optional<KidnapChoice> best;
    double best_score = -1.0;
    int examined = 0;
    for (int i = 0; i < 20000 && examined < 300; ++i) {
      const Point2 p = draw.Cell(rng);
      if (Distance(p, from) < min_d) continue;
      if (!ClearPoint(truth, sim, p) || built.StateAt(p) != mapping::CellState::kFree) continue;
      const Pose2 pose{p.x, p.y, draw.Yaw(rng)};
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
