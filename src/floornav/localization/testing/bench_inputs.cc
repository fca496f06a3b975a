#include "floornav/localization/testing/bench_inputs.h"

#include <algorithm>
#include <random>

#include "floornav/localization/testing/localization_testing.h"

namespace floornav::localization::testing {

mapping::OccupancyGrid BenchLocalMap(const mapping::OccupancyGrid& global, double size_m) {
  auto local = CutWindow(global, kBenchTruth, size_m);
  std::mt19937 rng(5);
  Degrade(local, Degradation{}, rng);
  return local;
}

BenchSearch MakeBenchSearch(const mapping::OccupancyGrid& global) {
  BenchSearch s;
  const internal::LikelihoodField field = internal::BuildLikelihoodField(global);
  s.grids = internal::BuildFieldSearchGrids(global, field, 0.1, 0.15, 0.5, 7);
  const auto points = internal::SampleFieldPoints(BenchLocalMap(global, 6.0), 0.25, 0.2, 0.2);
  Point2 centre;
  for (Point2 p : points.walls) centre += p;
  centre = centre / static_cast<double>(std::max<std::size_t>(1, points.walls.size()));
  for (Point2 p : points.walls) s.query.wall_points.push_back(p - centre);
  for (int d = -15; d <= 15; ++d) s.query.yaws.push_back(kBenchTruth.yaw_rad + DegToRad(2.0 * d));
  const Point2 landed = kBenchTruth * centre;
  const auto lo = s.grids.geometry.CellAt(landed - Point2{3, 3});
  const auto hi = s.grids.geometry.CellAt(landed + Point2{3, 3});
  s.query.x0 = lo.x;
  s.query.x1 = hi.x;
  s.query.y0 = lo.y;
  s.query.y1 = hi.y;
  s.query.keep = 2;
  return s;
}

internal::PeerQuery PeerQueryOf(const internal::CorrelativeQuery& query) {
  internal::PeerQuery q;
  q.points = query.wall_points;
  q.yaws = query.yaws;
  q.x0 = query.x0;
  q.x1 = query.x1;
  q.y0 = query.y0;
  q.y1 = query.y1;
  return q;
}

cv::Mat WallScores(const internal::FieldSearchGrids& grids) {
  const auto& walls = grids.walls;
  cv::Mat scores(walls.height, walls.width, CV_16S);
  for (int y = 0; y < walls.height; ++y)
    for (int x = 0; x < walls.width; ++x)
      scores.at<std::int16_t>(y, x) = static_cast<std::int16_t>(walls.at(0, x, y));
  return scores;
}

}  // namespace floornav::localization::testing
