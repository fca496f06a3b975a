// The camera renderer: per pixel, the nearest hit among the floor plane, vertical prisms
// (walls, boxes, grid-map cells, table tops), cylinders (pillars, table legs, people); then
// shading (floor textures, ambient + point lights, gloss, darkening at obstacle bases),
// exposure, blur and sensor noise. Ground truth comes with every frame: labels, depth and the
// world floor point of every floor pixel.
//
// Speed: the static scene sits in a uniform 2D grid; each 16x16 pixel tile gathers the
// primitives inside its horizontal view wedge (precomputed per camera, limited by the farthest
// floor hit of the tile), so a pixel tests a handful of primitives whatever the world size.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "floornav/core/geometry.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/world.h"

namespace floornav::sim {

inline constexpr std::uint8_t kLabelBeyond = 0;    // sky / outside the world / beyond range
inline constexpr std::uint8_t kLabelFloor = 1;     // the floor plane (floor squares included)
inline constexpr std::uint8_t kLabelObstacle = 2;  // anything above the floor, people included

struct RenderOutput {
  cv::Mat bgr;         // CV_8UC3, the camera image (blur + noise applied)
  cv::Mat labels;      // CV_8UC1, kLabel* per pixel (exact, no blur)
  cv::Mat depth_m;     // CV_32F, distance along the optical axis to the hit; 0 where beyond
  cv::Mat floor_xy_m;  // CV_32FC2, world (x, y) of the floor point of floor pixels; 0 elsewhere
};

// Where each person is at a given time (positions follow the world's waypoint loops).
Point2 PersonPositionAt(const Person& person, double time_s);

class Renderer {
 public:
  Renderer(const World& world, const SimCameraOptions& options);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  // Renders at the robot pose T_world_base; people stand where PersonPositionAt puts them at
  // time_s. Deterministic: same world, options, pose and time -> bit-identical output.
  RenderOutput Render(const Pose2& T_world_base, double time_s) const;
  // As above with explicit person positions (one per world person, e.g. from the Simulator,
  // whose people wait for the robot).
  RenderOutput Render(const Pose2& T_world_base, double time_s,
                      const std::vector<Point2>& person_positions) const;

  // The same image computed without the spatial index: every primitive is tested for every
  // pixel. The benchmark peer and a cross-check of the index; output identical to Render().
  RenderOutput RenderBruteForce(const Pose2& T_world_base, double time_s) const;
  // The same straightforward renderer with the uniform grid of primitives: each pixel tests the
  // primitives of the grid cells under its tile's view wedge (no sorting, no batching), every
  // light. The benchmark's second peer; output identical to RenderBruteForce().
  RenderOutput RenderWithGridIndex(const Pose2& T_world_base, double time_s) const;

  const SimCameraOptions& options() const;
  const World& world() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace floornav::sim
