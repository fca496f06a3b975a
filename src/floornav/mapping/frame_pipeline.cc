#include "floornav/mapping/frame_pipeline.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "floornav/core/check.h"

namespace floornav::mapping {
namespace {

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

std::optional<vision::FloorSegmenter> MakeSegmenter(
    const std::optional<vision::SegmentationOptions>& options) {
  if (!options) return std::nullopt;
  return vision::FloorSegmenter(*options);
}

}  // namespace

FramePipeline::FramePipeline(std::optional<vision::FloorSegmenter> segmenter,
                             FrameIntegrator integrator, std::optional<SonarVoteOptions> sonar,
                             std::vector<Pose2> sonar_poses)
    : segmenter_(std::move(segmenter)),
      integrator_(std::move(integrator)),
      sonar_(std::move(sonar)),
      sonar_poses_(std::move(sonar_poses)) {}

FramePipeline::FramePipeline(FramePipelineSetup setup)
    : FramePipeline(MakeSegmenter(setup.segmentation),
                    FrameIntegrator(setup.camera, setup.frame, setup.resolution_m),
                    std::move(setup.sonar), std::move(setup.sonar_poses)) {}

Expected<FramePipeline> FramePipeline::Make(FramePipelineSetup setup) {
  if (setup.segmentation) {
    if (auto ok = vision::Validate(*setup.segmentation); !ok) return tl::unexpected(ok.error());
  }
  auto integrator = FrameIntegrator::Make(setup.camera, setup.frame, setup.resolution_m);
  if (!integrator) return tl::unexpected(integrator.error());
  return FramePipeline(MakeSegmenter(setup.segmentation), std::move(*integrator),
                       std::move(setup.sonar), std::move(setup.sonar_poses));
}

Expected<cv::Mat> FramePipeline::Segment(const cv::Mat& bgr) {
  FLOORNAV_CHECK_MSG(segmenter_.has_value(), "FramePipeline::Segment without segmentation");
  return segmenter_->Segment(bgr);
}

Expected<IntegrationStats> FramePipeline::IntegrateMask(const cv::Mat& floor_mask,
                                                        const Pose2& T_map_base, VoteGrid& grid,
                                                        std::vector<OccupiedVote>* occupied) const {
  return integrator_.Integrate(floor_mask, T_map_base, grid, occupied);
}

Expected<SonarVoteStats> FramePipeline::IntegrateSonar(const std::vector<double>& ranges_m,
                                                       const Pose2& T_map_base,
                                                       VoteGrid& grid) const {
  if (!sonar_ || ranges_m.empty()) return SonarVoteStats{};
  const std::size_t n = std::min(ranges_m.size(), sonar_poses_.size());
  std::vector<SonarReading> readings;
  readings.reserve(n);
  for (std::size_t i = 0; i < n; ++i) readings.push_back({sonar_poses_[i], ranges_m[i]});
  return mapping::IntegrateSonar(readings, T_map_base, *sonar_, grid);
}

Expected<FrameVotes> FramePipeline::AddFrame(const PipelineFrame& frame, VoteGrid& grid) {
  FrameVotes votes;
  cv::Mat mask = frame.floor_mask;
  if (mask.empty()) {
    const auto t_segment = std::chrono::steady_clock::now();
    auto segmented = Segment(frame.bgr);
    votes.segment_ms = MsSince(t_segment);
    if (!segmented) return tl::unexpected(segmented.error());
    mask = std::move(*segmented);
  }
  const auto t_integrate = std::chrono::steady_clock::now();
  auto camera = IntegrateMask(mask, frame.T_map_base, grid);
  votes.integrate_ms = MsSince(t_integrate);
  if (!camera) return tl::unexpected(camera.error());
  votes.camera = *camera;
  auto sonar = IntegrateSonar(frame.sonar_ranges_m, frame.T_map_base, grid);
  if (!sonar) return tl::unexpected(sonar.error());
  votes.sonar = *sonar;
  return votes;
}

const vision::SegmentationOptions& FramePipeline::segmentation() const {
  FLOORNAV_CHECK_MSG(segmenter_.has_value(), "FramePipeline has no segmentation");
  return segmenter_->options();
}

}  // namespace floornav::mapping
