#include "floornav/localization/testing/sim_relocalization.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/tour.h"
#include "floornav/sim/world.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::localization::testing {
namespace {

using mapping::CellState;

using Waypoint = sim::TourWaypoint;
using sim::MakeTour;

std::vector<Waypoint> OfficeTour(const std::string& name) {
  if (name == "corridor") {
    // The mission's goto phase: start (1.5, 7.5) to the corridor's end (18.5, 7.5).
    return {{{1.5, 7.5}}, {{18.5, 7.5}, true}, {{18.0, 7.5}}};
  }
  if (name == "rooms") {
    return {{{1.5, 7.5}, true},  {{4.45, 7.5}}, {{4.45, 5.6}},       {{3.0, 3.5}, true},
            {{6.8, 2.0}, true},  {{7.3, 5.2}},  {{4.45, 5.6}},       {{4.45, 7.5}},
            {{6.45, 7.5}},       {{6.45, 9.6}}, {{2.2, 10.0}, true}, {{2.0, 13.8}, true},
            {{7.5, 13.5}, true}, {{6.45, 9.6}}};
  }
  return sim::OfficeTourWaypoints();
}

bool Clear(const mapping::OccupancyGrid& truth, Point2 p, double r) {
  for (double dx = -r; dx <= r + 1e-9; dx += 0.05)
    for (double dy = -r; dy <= r + 1e-9; dy += 0.05)
      if (dx * dx + dy * dy <= r * r && truth.StateAt(p + Point2{dx, dy}) != CellState::kFree)
        return false;
  return true;
}

}  // namespace

struct SimRelocalization::Impl {
  SimRelocalizationOptions options;
  sim::World world;
  sim::SimCameraOptions camera_options;
  std::unique_ptr<sim::Renderer> renderer;
  std::unique_ptr<mapping::FrameIntegrator> integrator;
  std::unique_ptr<mapping::FrameIntegrator> local_integrator;
  mapping::OccupancyGrid reference;
  mapping::OccupancyGrid truth;

  cv::Mat Mask(const Pose2& pose, double time_s, vision::FloorSegmenter& segmenter) const {
    const sim::RenderOutput r = renderer->Render(pose, time_s);
    if (!options.vision) {
      cv::Mat mask;
      cv::compare(r.labels, cv::Scalar(sim::kLabelFloor), mask, cv::CMP_EQ);
      return mask;
    }
    auto mask = segmenter.Segment(r.bgr);
    FLOORNAV_CHECK(mask.has_value());
    return *mask;
  }

  // Frames at true_poses, integrated at map_poses.
  mapping::VoteGrid Map(const std::vector<Pose2>& true_poses, const std::vector<Pose2>& map_poses,
                        const mapping::FrameIntegrator& integrator) const {
    vision::FloorSegmenter segmenter(vision::SegmentationOptions{});
    mapping::VoteGrid grid;
    for (std::size_t i = 0; i < true_poses.size(); ++i) {
      const cv::Mat mask = Mask(true_poses[i], 0.2 * static_cast<double>(i), segmenter);
      (void)integrator.Integrate(mask, map_poses[i], grid);
    }
    return grid;
  }
};

SimRelocalization::SimRelocalization() : impl_(std::make_unique<Impl>()) {}
SimRelocalization::~SimRelocalization() = default;

Expected<std::unique_ptr<SimRelocalization>> SimRelocalization::Make(
    const SimRelocalizationOptions& o) {
  auto world = sim::LoadWorld(o.world);
  if (!world) return tl::unexpected(world.error());
  std::unique_ptr<SimRelocalization> h(new SimRelocalization());
  Impl& m = *h->impl_;
  m.options = o;
  m.world = std::move(*world);
  m.world.people.clear();
  if (o.half_resolution) {
    auto& k = m.camera_options.intrinsics;
    k.width_px = 384;
    k.height_px = 256;
    k.fx_px = k.fy_px = 300;
    k.cx_px = 191.5;
    k.cy_px = 127.5;
  }
  m.renderer = std::make_unique<sim::Renderer>(m.world, m.camera_options);
  mapping::FrameIntegratorOptions fo;
  fo.max_range_m = o.max_range_m;
  auto integrator =
      mapping::FrameIntegrator::Make(sim::TrueFloorCamera(m.camera_options), fo, 0.05);
  if (!integrator) return tl::unexpected(integrator.error());
  m.integrator = std::make_unique<mapping::FrameIntegrator>(std::move(*integrator));
  fo.max_range_m = o.local_max_range_m > 0 ? o.local_max_range_m : o.max_range_m;
  auto local_integrator =
      mapping::FrameIntegrator::Make(sim::TrueFloorCamera(m.camera_options), fo, 0.05);
  if (!local_integrator) return tl::unexpected(local_integrator.error());
  m.local_integrator = std::make_unique<mapping::FrameIntegrator>(std::move(*local_integrator));
  m.truth = sim::RasterizeWorld(m.world, 0.05);
  const std::vector<Pose2> tour = MakeTour(OfficeTour(o.tour), o.tour_step_m, o.tour_turn_rad);
  m.reference = m.Map(tour, tour, *m.integrator).ToOccupancyGrid();
  return h;
}

const mapping::OccupancyGrid& SimRelocalization::reference() const { return impl_->reference; }
const mapping::OccupancyGrid& SimRelocalization::truth() const { return impl_->truth; }

std::optional<Pose2> SimRelocalization::RandomKidnapPose(std::mt19937_64& rng) const {
  const auto& g = impl_->truth.geometry();
  std::uniform_int_distribution<int> ux(0, std::max(0, g.width - 1));
  std::uniform_int_distribution<int> uy(0, std::max(0, g.height - 1));
  std::uniform_real_distribution<double> uyaw(-kPi, kPi);
  for (int i = 0; i < 20000; ++i) {
    const Point2 p = g.CellCenter({ux(rng), uy(rng)});
    if (!Clear(impl_->truth, p, 0.35)) continue;
    int known = 0;
    for (double dx = -1.0; dx <= 1.0; dx += 0.5)
      for (double dy = -1.0; dy <= 1.0; dy += 0.5)
        if (impl_->reference.StateAt(p + Point2{dx, dy}) == CellState::kFree) ++known;
    if (known < 18) continue;
    return Pose2{p.x, p.y, uyaw(rng)};
  }
  return std::nullopt;
}

KidnapTrial SimRelocalization::BuildLocalMap(const Pose2& start) const {
  const SimRelocalizationOptions& o = impl_->options;
  std::vector<Pose2> truth_poses, local_poses;
  const double k = 1.0 + o.spin_yaw_scale_error;
  // Local frame: the start pose is the origin.
  auto spin = [&](const Pose2& at_true, const Pose2& at_local) {
    for (double t = 0; t <= o.spin_rad + 1e-9; t += o.spin_step_rad) {
      truth_poses.push_back({at_true.x, at_true.y, NormalizeAngle(at_true.yaw_rad + t)});
      local_poses.push_back({at_local.x, at_local.y, NormalizeAngle(at_local.yaw_rad + k * t)});
    }
  };
  spin(start, Pose2{});
  Pose2 at = start;
  std::vector<Point2> visited = {start.translation()};
  for (int move = 0; o.move_m > 0 && move < o.moves; ++move) {
    // Drive along the clearest of 16 headings (preferring new ground), as far as move_m.
    double best_yaw = at.yaw_rad, best_value = -1e9;
    for (int d = 0; d < 16; ++d) {
      const double yaw = at.yaw_rad + d * kPi / 8;
      double s = 0;
      while (s < o.move_m + 0.5 &&
             Clear(impl_->truth,
                   at.translation() + (s + 0.05) * Point2{std::cos(yaw), std::sin(yaw)}, 0.3))
        s += 0.05;
      const Point2 end =
          at.translation() + std::min(s, o.move_m) * Point2{std::cos(yaw), std::sin(yaw)};
      double nearest = 1e9;
      for (Point2 v : visited) nearest = std::min(nearest, Distance(v, end));
      const double value = std::min(s, o.move_m + 0.4) + 0.5 * nearest;
      if (value > best_value) {
        best_value = value;
        best_yaw = yaw;
      }
    }
    double best_free = 0;
    while (best_free < o.move_m + 0.5 &&
           Clear(impl_->truth,
                 at.translation() +
                     (best_free + 0.05) * Point2{std::cos(best_yaw), std::sin(best_yaw)},
                 0.3))
      best_free += 0.05;
    const double len = std::min(o.move_m, std::max(0.0, best_free - 0.4));
    const Pose2 t0{at.x, at.y, best_yaw};
    const Pose2 l0 = Inverse(start) * t0;  // (turn first: included in the frames below)
    Pose2 tp = t0, lp = l0;
    for (double s = 0.1; s <= len + 1e-9; s += 0.1) {
      tp = t0 * Pose2{s, 0, 0};
      lp = l0 * Pose2{s, 0, 0};
      truth_poses.push_back(tp);
      local_poses.push_back(lp);
    }
    spin(tp, lp);
    at = tp;
    visited.push_back(at.translation());
  }
  KidnapTrial trial;
  trial.true_start = start;
  trial.T_global_local = start;
  trial.local = impl_->Map(truth_poses, local_poses, *impl_->local_integrator).ToOccupancyGrid();
  return trial;
}

}  // namespace floornav::localization::testing
