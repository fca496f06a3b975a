#include "floornav/eval/studies/sim_vision_study.h"

#include <fmt/format.h>

#include <cmath>
#include <random>

#include "floornav/eval/acceptance_options.h"
#include "floornav/eval/studies/acceptance_study.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/sim/crowd.h"
#include "floornav/sim/renderer.h"
#include "floornav/sim/world.h"

namespace floornav::eval::studies {
namespace {

// A pose's clearance: the robot's camera stands where the robot fits.
constexpr double kClearanceM = 0.35;
constexpr double kGridResolutionM = 0.1;
// A frame with less floor than this share faces a wall from up close and is drawn again.
constexpr double kMinFloorShare = 0.05;
constexpr int kDrawsPerFrame = 200;

struct Frame {
  cv::Mat bgr;
  cv::Mat truth;  // 255 floor, 0 not floor
};

// The world as acceptance drives it: its own people, and in a ROS map world the default crowd.
Expected<sim::World> LoadWithPeople(const std::string& data_dir, const std::string& name,
                                    std::uint64_t seed) {
  auto file = ResolveWorld(data_dir, name);
  if (!file) return tl::unexpected(file.error());
  auto world = sim::LoadWorld(*file);
  if (!world) return tl::unexpected(Annotate(world.error(), name));
  if (world->grid_walls) {
    sim::CrowdOptions crowd;
    crowd.count = kDefaultMapPeople;
    crowd.seed = seed;
    if (auto ok = sim::AddCrowd(*world, crowd); !ok)
      return tl::unexpected(Annotate(ok.error(), name));
  }
  return world;
}

Expected<std::vector<Frame>> RenderFrames(const sim::World& world, const std::string& name,
                                          const sim::SimCameraOptions& camera, std::uint64_t seed,
                                          int count) {
  const sim::Renderer renderer(world, camera);
  const mapping::OccupancyGrid grid = sim::RasterizeWorld(world, kGridResolutionM);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(world.bounds_min.x, world.bounds_max.x);
  std::uniform_real_distribution<double> uy(world.bounds_min.y, world.bounds_max.y);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  std::uniform_real_distribution<double> time_s(0.0, 600.0);
  std::vector<Frame> frames;
  for (long draws = 0; static_cast<int>(frames.size()) < count; ++draws) {
    if (draws >= static_cast<long>(kDrawsPerFrame) * count) {
      return MakeError(ErrorCode::kNoPath,
                       "{}: only {} of {} frames found with {:.2f} m of free floor around the "
                       "robot in {} random draws",
                       name, frames.size(), count, kClearanceM, draws);
    }
    const Point2 p{ux(rng), uy(rng)};
    const double heading = yaw(rng);
    const double t = time_s(rng);
    if (!grid.IsFreeAround(p, kClearanceM)) continue;
    const sim::RenderOutput out = renderer.Render(Pose2{p.x, p.y, heading}, t);
    cv::Mat truth = out.labels == sim::kLabelFloor;
    if (cv::countNonZero(truth) < kMinFloorShare * static_cast<double>(truth.total())) continue;
    frames.push_back({out.bgr, std::move(truth)});
  }
  return frames;
}

cv::Mat BottomThird(const cv::Mat& m) { return m.rowRange(2 * m.rows / 3, m.rows); }

void Accumulate(vision::MaskScore& sum, const vision::MaskScore& s) {
  sum.iou += s.iou;
  sum.precision += s.precision;
  sum.recall += s.recall;
}

// Per-frame scores summed over frames, over all pixels and over the bottom third.
struct Sums {
  vision::MaskScore all, bottom;
  int n = 0;
  void Add(const Sums& s) {
    Accumulate(all, s.all);
    Accumulate(bottom, s.bottom);
    n += s.n;
  }
  double Mean(double sum) const { return n > 0 ? sum / n : 0.0; }
};

}  // namespace

Expected<std::vector<Measurement>> RunSimVisionStudy(const SimVisionStudyInputs& in,
                                                     const RunConfig& config,
                                                     const ProgressFn& progress) {
  std::vector<std::string> profiles = in.profiles;
  if (profiles.empty()) profiles = {"paper", "default", "learned"};
  std::vector<vision::SegmentationOptions> options;
  for (const auto& profile : profiles) {
    vision::SegmentationOptions o = in.base;
    o.profile = profile;
    o.keep_debug = false;
    if (auto ok = vision::Validate(o); !ok) return tl::unexpected(ok.error());
    options.push_back(std::move(o));
  }
  std::vector<Sums> totals(profiles.size());
  std::vector<Measurement> per_world;
  for (std::size_t wi = 0; wi < in.worlds.size(); ++wi) {
    const std::string& name = in.worlds[wi];
    const std::uint64_t seed = in.seed * 7919 + wi;
    auto world = LoadWithPeople(in.data_dir, name, seed);
    if (!world) return tl::unexpected(world.error());
    if (progress) {
      progress(fmt::format("vision (simulator): {}, {} frames, seed {}", name, in.frames_per_world,
                           in.seed));
    }
    auto frames = RenderFrames(*world, name, config.sim.camera, seed, in.frames_per_world);
    if (!frames) return tl::unexpected(frames.error());
    for (std::size_t pi = 0; pi < profiles.size(); ++pi) {
      Sums here;
      for (const Frame& f : *frames) {
        // One segmenter per frame: the frames are unrelated poses (no temporal model).
        vision::FloorSegmenter segmenter(options[pi]);
        auto mask = segmenter.Segment(f.bgr);
        if (!mask) return MakeError(mask.error().code, "{}: {}", name, mask.error().message);
        Accumulate(here.all, vision::ScoreMask(*mask, f.truth));
        Accumulate(here.bottom, vision::ScoreMask(BottomThird(*mask), BottomThird(f.truth)));
        ++here.n;
      }
      const std::string where =
          fmt::format("simulator frames, {}, seed {}, profile {}", name, in.seed, profiles[pi]);
      per_world.push_back(
          {"vision", "floor IoU", where + ", all pixels", here.Mean(here.all.iou), here.n});
      per_world.push_back({"vision", "precision", where + ", bottom third",
                           here.Mean(here.bottom.precision), here.n});
      totals[pi].Add(here);
    }
  }
  std::vector<Measurement> out;
  for (std::size_t pi = 0; pi < profiles.size(); ++pi) {
    const Sums& s = totals[pi];
    const std::string where = fmt::format(
        "simulator frames, the split's worlds, its first seed, profile {}", profiles[pi]);
    for (const auto& [region, score] :
         {std::pair{"all pixels", s.all}, std::pair{"bottom third", s.bottom}}) {
      const std::string conditions = fmt::format("{}, {}", where, region);
      out.push_back({"vision", "floor IoU", conditions, s.Mean(score.iou), s.n});
      out.push_back({"vision", "precision", conditions, s.Mean(score.precision), s.n});
      out.push_back({"vision", "recall", conditions, s.Mean(score.recall), s.n});
    }
  }
  out.insert(out.end(), per_world.begin(), per_world.end());
  return out;
}

}  // namespace floornav::eval::studies
