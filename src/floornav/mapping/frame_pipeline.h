// Frames to map (paper §3-§4): a camera frame is segmented into a floor mask (vision), the mask
// is voted into a vote grid at the frame's pose (FrameIntegrator), and the sonar ranges taken
// with it are voted too (IntegrateSonar). Every path from frames to a map goes through this one
// object: the map command does all three steps per recorded frame (AddFrame); the navigator's
// live map calls the steps one by one, because it looks at the mask before deciding to
// integrate it, votes the same mask into two grids, and gets sonar scans apart from frames.
//
// The pipeline holds no grid: callers pass the grid, so one pipeline serves several grids.
// Segmentation keeps a model between frames (vision::FloorSegmenter), so one pipeline serves
// one camera stream, in time order, on one thread.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/sonar_votes.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/vision/floor_segmenter.h"

namespace floornav::mapping {

// What a pipeline is made of; the sections come from the configuration (MappingOptions,
// vision::SegmentationOptions), adapted by the caller (e.g. the sonar's range capped by the
// recording's).
struct FramePipelineSetup {
  camera::FloorCamera camera;  // the frames' camera (its image size is the masks' size)
  // The segmenter's options; nullopt when the masks come from elsewhere (ground-truth labels):
  // then only masks go in (Segment, or AddFrame without a mask, is a bug).
  std::optional<vision::SegmentationOptions> segmentation;
  FrameIntegratorOptions frame;
  double resolution_m = 0.05;  // the grids' resolution
  // How sonar ranges vote; nullopt: the sonar does not vote.
  std::optional<SonarVoteOptions> sonar;
  // T_base_sonar of each transducer, in the order of the ranges.
  std::vector<Pose2> sonar_poses;
};

// One frame for AddFrame.
struct PipelineFrame {
  cv::Mat bgr;         // the camera image, segmented when floor_mask is empty
  cv::Mat floor_mask;  // a mask made elsewhere (CV_8UC1, >= 128 floor), used as it is
  Pose2 T_map_base;    // where the robot stood, in the grid's frame
  std::vector<double> sonar_ranges_m;  // taken with the frame; empty: no sonar votes
};

struct FrameVotes {
  IntegrationStats camera;
  SonarVoteStats sonar;
  double segment_ms = 0.0;    // segmenting the image (0 when the mask was given)
  double integrate_ms = 0.0;  // voting the mask (the sonar's votes not included)
};

class FramePipeline {
 public:
  // FLOORNAV_CHECKs what Make reports (programmer errors; use Make for user input).
  explicit FramePipeline(FramePipelineSetup setup);
  // kInvalidArgument: invalid segmentation options (vision::Validate), or what
  // FrameIntegrator::Make reports (frame options, resolution, camera). The sonar options are
  // checked by IntegrateSonar when it votes.
  static Expected<FramePipeline> Make(FramePipelineSetup setup);

  // Step 1: the floor mask of a camera image (FloorSegmenter::Segment; its errors).
  Expected<cv::Mat> Segment(const cv::Mat& bgr);

  // Step 2: votes a floor mask into `grid` at T_map_base (FrameIntegrator::Integrate; its
  // errors, nothing voted). `occupied`, when given, receives the cells voted occupied.
  Expected<IntegrationStats> IntegrateMask(const cv::Mat& floor_mask, const Pose2& T_map_base,
                                           VoteGrid& grid,
                                           std::vector<OccupiedVote>* occupied = nullptr) const;

  // Step 3: votes sonar ranges into `grid` at T_map_base; ranges_m[i] is the echo of
  // transducer i, and ranges past the layout's end are ignored. Without sonar options, or with
  // no ranges, nothing is voted and the stats are zero. Errors: those of mapping::IntegrateSonar
  // (nothing voted).
  Expected<SonarVoteStats> IntegrateSonar(const std::vector<double>& ranges_m,
                                          const Pose2& T_map_base, VoteGrid& grid) const;

  // The three steps for one frame, in order; the first error stops it (earlier steps' votes
  // stay in the grid, as they would with the steps called one by one).
  Expected<FrameVotes> AddFrame(const PipelineFrame& frame, VoteGrid& grid);

  bool segments() const { return segmenter_.has_value(); }
  bool votes_sonar() const { return sonar_.has_value(); }
  // The segmentation options in force, profile resolved. FLOORNAV_CHECKs segments().
  const vision::SegmentationOptions& segmentation() const;
  const FrameIntegrator& integrator() const { return integrator_; }
  const std::vector<Pose2>& sonar_poses() const { return sonar_poses_; }

 private:
  FramePipeline(std::optional<vision::FloorSegmenter> segmenter, FrameIntegrator integrator,
                std::optional<SonarVoteOptions> sonar, std::vector<Pose2> sonar_poses);

  std::optional<vision::FloorSegmenter> segmenter_;
  FrameIntegrator integrator_;
  std::optional<SonarVoteOptions> sonar_;
  std::vector<Pose2> sonar_poses_;
};

}  // namespace floornav::mapping
