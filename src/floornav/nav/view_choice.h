// The geometry of a frontier exploration's next view (DESIGN §5, kExplore): what the camera
// maps from a pose (its floor footprint, cut by the first obstacle along each ray), and how far
// the robot drives to a place (path lengths over the cells it may drive through). Pure grid
// algorithms; the Explorer decides with them.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"

namespace floornav::nav {

// The camera's floor footprint in base_link as a fan of rays from the robot's centre: along
// the ray at angle_rad (0 = ahead, counter-clockwise positive) the floor from near_m to far_m
// is in the image and within the mapping range.
struct ViewFootprint {
  struct Ray {
    double angle_rad = 0.0;
    double near_m = 0.0;
    double far_m = 0.0;
  };
  std::vector<Ray> rays;  // by increasing angle, ray_step_rad apart
  double ray_step_rad = 0.0;
  double far_m = 0.0;  // the largest far_m of any ray
};

// The footprint of `camera`: every ray_step_rad, the floor points (sampled every step_m out to
// max_range_m, from min_range_m) whose pixel lies inside the image. Rays that see no floor are
// left out.
ViewFootprint CameraFootprint(const camera::FloorCamera& camera, double min_range_m,
                              double max_range_m, double ray_step_rad = 0.03, double step_m = 0.05);

// Path lengths from `start` over the cells of `geometry` flagged in `passable` (row-major,
// 8-connected moves of one cell or a diagonal); infinity where not reached. `start`'s own cell
// is the source even when it is not passable (the robot stands there).
struct DistanceField {
  mapping::GridGeometry geometry;
  std::vector<float> metres;  // row-major; infinity where not reached

  // The path length to p's cell; infinity outside the grid or where not reached.
  double At(Point2 p) const;
};
DistanceField ComputeDistanceField(const mapping::GridGeometry& geometry,
                                   const std::vector<std::uint8_t>& passable, Point2 start);

// What one view maps of `map`: rays from the robot's centre stepped a fraction of a cell at a
// time and stopped at the first occupied cell (cells outside the grid are unknown). `ignored`
// (row-major over map, may be empty) marks unknown cells not worth counting; `ignored_outside`
// says the same for a point outside the grid.
class ViewCounter {
 public:
  ViewCounter(const mapping::OccupancyGrid& map, const ViewFootprint& footprint,
              const std::vector<std::uint8_t>& ignored,
              std::function<bool(Point2)> ignored_outside);

  // The unknown floor area (m²) the footprint covers from `pose`, in polar measure (each ray
  // sample stands for r * ray_step * step of floor), so overlapping samples near the robot do
  // not count twice.
  double UnknownArea(const Pose2& pose) const;
  // UnknownArea for `headings` headings evenly spaced from 0 at `position` (index k: heading
  // 2 pi k / headings), from one fan of rays all round.
  std::vector<double> UnknownAreaAllRound(Point2 position, int headings) const;
  // The centres of the unknown cells the footprint covers from `pose`, each once.
  std::vector<Point2> UnknownCells(const Pose2& pose) const;

 private:
  // Per ray sample from `origin` along `angle`: the unknown area at each step until blocked.
  void CastRay(Point2 origin, double angle, std::vector<double>& cumulative) const;

  const mapping::OccupancyGrid& map_;
  const ViewFootprint& footprint_;
  const std::vector<std::uint8_t>& ignored_;
  std::function<bool(Point2)> ignored_outside_;
  double step_m_;
};

// The row-major offset of cell c of a grid with geometry g (c inside the grid).
inline std::size_t CellOffset(const mapping::GridGeometry& g, mapping::CellIndex c) {
  return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(g.width) +
         static_cast<std::size_t>(c.x);
}

inline constexpr double kUnreached = std::numeric_limits<double>::infinity();

}  // namespace floornav::nav
