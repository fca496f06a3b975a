// Integration of one segmented camera frame into the vote grid (paper §4, DESIGN §3).
//
// What a floor-plane camera can know, and nothing more:
// - a floor pixel says its floor point is free;
// - an obstacle pixel is above the floor, so its floor projection means nothing; only the FOOT
//   of the obstacle (the lowest non-floor pixel of each image column, after a run-length filter
//   that ignores non-floor runs shorter than min_obstacle_run_px) says "occupied";
// - a column whose obstacle starts at the image's bottom row shows no foot at all (the base is
//   nearer than the nearest visible floor, e.g. a wall right in front): it votes nothing, since
//   the bottom pixel's floor point would put the obstacle behind the real one;
// - everything beyond the foot in that column is unseen and keeps its vote;
// - floor beyond max_range_m is ignored (far pixels are coarse and badly calibrated).
//
// Cost: the constructor precomputes, per calibration, a lattice in base_link (step res/2) giving
// for each floor point within range the pixel that sees it, plus every in-range pixel's floor
// point. A frame then costs one vectorised bottom-up pass over the in-range rows to find each
// column's foot, and one lookup per visible map cell (each map cell voted at most once per
// frame), so the cost follows the visible cells, not the pixels.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping {

struct FrameIntegratorOptions {
  // Floor points farther from base_link are ignored. 3 m: beyond it the pixels of the paper's
  // camera are coarse and their false obstacles close corridors' ends (figures: CHANGELOG.md).
  double max_range_m = 3.0;
  double min_range_m = 0.0;            // nearer ones too (e.g. the robot's own bumper in view)
  int min_obstacle_run_px = 3;         // shorter non-floor runs (noise) do not make a foot
  bool vote_free = true;               // floor pixels vote free
  bool vote_obstacles = true;          // feet vote occupied
  bool blind_when_foot_hidden = true;  // see above; false: the bottom pixel is the foot
};

template <class V>
void VisitFields(FrameIntegratorOptions& o, V& v) {
  v("max_range_m", o.max_range_m);
  v("min_range_m", o.min_range_m);
  v("min_obstacle_run_px", o.min_obstacle_run_px);
  v("vote_free", o.vote_free);
  v("vote_obstacles", o.vote_obstacles);
  v("blind_when_foot_hidden", o.blind_when_foot_hidden);
}

// kInvalidArgument: ranges not finite, max <= min, min < 0, run < 1 or > 255.
Expected<void> Validate(const FrameIntegratorOptions& options);

struct IntegrationStats {
  int free_cells = 0;         // map cells voted free this frame
  int occupied_cells = 0;     // map cells voted occupied this frame
  int columns_with_foot = 0;  // image columns whose foot lies within range
  int cells_examined = 0;     // map cells looked up (the frame's cost)
};

// A cell the frame voted occupied, with its vote before that vote (for callers that tell an
// obstacle on floor seen free before, e.g. a person who walked in, from one never seen free).
struct OccupiedVote {
  CellIndex cell;
  int vote_before = 0;
};

class FrameIntegrator {
 public:
  // Checks Validate(options), resolution_m > 0 and a valid camera (programmer errors; use
  // Make for user input).
  FrameIntegrator(const camera::FloorCamera& camera, const FrameIntegratorOptions& options,
                  double resolution_m);
  static Expected<FrameIntegrator> Make(const camera::FloorCamera& camera,
                                        const FrameIntegratorOptions& options, double resolution_m);

  // floor_mask: CV_8UC1 of the camera's size, >= 128 floor (255), < 128 not floor (0).
  // Errors (nothing voted): kInvalidArgument for a mask of the wrong size or type, a non-finite
  // pose, or a grid of another resolution. When occupied is given, it receives the cells voted
  // occupied (replacing its contents).
  Expected<IntegrationStats> Integrate(const cv::Mat& floor_mask, const Pose2& T_map_base,
                                       VoteGrid& grid,
                                       std::vector<OccupiedVote>* occupied = nullptr) const;

  // The foot row of each column for this mask (-1: no foot in range; height_px(): blind
  // column). For tests and pictures.
  std::vector<int> FindFeet(const cv::Mat& floor_mask) const;

  const FrameIntegratorOptions& options() const { return options_; }
  double resolution_m() const { return resolution_m_; }
  int width_px() const { return width_; }
  int height_px() const { return height_; }
  // Number of base_link lattice points within range (the visible floor).
  std::size_t VisibleLatticePoints() const { return visible_points_; }
  // The visible floor region in base_link (convex hull of the lattice points), for pictures.
  const std::vector<Point2>& VisibleHull() const { return hull_base_; }

 private:
  struct Lattice {
    double x0 = 0, y0 = 0, step = 0;
    int nx = 0, ny = 0;
    // Per lattice node: packed pixel (v << 16 | u), or kNone.
    std::vector<std::uint32_t> pixel;
  };
  static constexpr std::uint32_t kNone = 0xffffffffu;

  FrameIntegratorOptions options_;
  double resolution_m_ = 0.05;
  int width_ = 0;
  int height_ = 0;
  int top_row_ = 0;  // the highest (smallest v) row with an in-range floor point
  Lattice lattice_;
  std::vector<Point2> hull_base_;
  std::size_t visible_points_ = 0;
  // Floor point (base_link, float) of every pixel in rows [top_row_, height_), NaN when out of
  // range or above the horizon.
  std::vector<float> pixel_base_x_;
  std::vector<float> pixel_base_y_;
};

}  // namespace floornav::mapping
