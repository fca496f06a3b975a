#include "floornav/mapping/frame_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <random>

#include "floornav/mapping/testing/synthetic_camera.h"

namespace floornav::mapping {
namespace {

using testing::MakePinholeFloorCamera;
using testing::MaskFromFloorPredicate;

// A floor with a wall 2 m ahead.
cv::Mat CorridorMask(const camera::FloorCamera& cam) {
  return MaskFromFloorPredicate(cam, [](Point2 p) { return p.x < 2.0; });
}

// A noisy grey floor below a beige wall: an image the segmenter finds a floor in.
cv::Mat CorridorImage(const camera::FloorCamera& cam) {
  cv::Mat bgr(cam.height_px, cam.width_px, CV_8UC3);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 3.0f);
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3f c = y >= bgr.rows / 2 ? cv::Vec3f{150, 140, 120} : cv::Vec3f{120, 190, 215};
      cv::Vec3b& p = bgr.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) p[k] = cv::saturate_cast<std::uint8_t>(c[k] + noise(rng));
    }
  }
  return bgr;
}

std::vector<std::int8_t> AllVotes(const VoteGrid& grid) {
  return grid.VotesIn(grid.AllocatedBounds());
}

FramePipelineSetup TestSetup(const camera::FloorCamera& cam) {
  FramePipelineSetup setup;
  setup.camera = cam;
  setup.segmentation = vision::SegmentationOptions{};
  setup.sonar = SonarVoteOptions{};
  setup.sonar_poses = {{0.2, 0.0, 0.0}, {0.0, 0.2, 1.5}};
  return setup;
}

class FramePipelineTest : public ::testing::Test {
 protected:
  camera::FloorCamera cam_ = MakePinholeFloorCamera();
  const Pose2 pose_{1.0, -0.5, 0.3};
};

TEST_F(FramePipelineTest, AGivenMaskVotesWhatTheIntegratorVotes) {
  FramePipeline pipeline(TestSetup(cam_));
  const cv::Mat mask = CorridorMask(cam_);
  VoteGrid by_pipeline, by_hand;
  PipelineFrame frame;
  frame.floor_mask = mask;
  frame.T_map_base = pose_;
  auto votes = pipeline.AddFrame(frame, by_pipeline);
  ASSERT_TRUE(votes) << votes.error().message;
  const FrameIntegrator integrator(cam_, FrameIntegratorOptions{}, 0.05);
  auto stats = integrator.Integrate(mask, pose_, by_hand);
  ASSERT_TRUE(stats);
  EXPECT_GT(votes->camera.free_cells, 100);
  EXPECT_GT(votes->camera.occupied_cells, 10);
  EXPECT_EQ(votes->camera.free_cells, stats->free_cells);
  EXPECT_EQ(votes->camera.occupied_cells, stats->occupied_cells);
  EXPECT_EQ(votes->segment_ms, 0.0);
  EXPECT_EQ(by_pipeline.AllocatedBounds(), by_hand.AllocatedBounds());
  EXPECT_EQ(AllVotes(by_pipeline), AllVotes(by_hand));
}

TEST_F(FramePipelineTest, AnImageIsSegmentedThenIntegrated) {
  FramePipeline pipeline(TestSetup(cam_));
  ASSERT_TRUE(pipeline.segments());
  const cv::Mat image = CorridorImage(cam_);
  VoteGrid by_pipeline, by_hand;
  PipelineFrame frame;
  frame.bgr = image;
  frame.T_map_base = pose_;
  auto votes = pipeline.AddFrame(frame, by_pipeline);
  ASSERT_TRUE(votes) << votes.error().message;
  EXPECT_GT(votes->camera.free_cells, 100);

  vision::FloorSegmenter segmenter{vision::SegmentationOptions{}};
  auto mask = segmenter.Segment(image);
  ASSERT_TRUE(mask);
  const FrameIntegrator integrator(cam_, FrameIntegratorOptions{}, 0.05);
  ASSERT_TRUE(integrator.Integrate(*mask, pose_, by_hand));
  EXPECT_EQ(AllVotes(by_pipeline), AllVotes(by_hand));
}

TEST_F(FramePipelineTest, SonarRangesVoteAtTheirTransducersAndExtraRangesAreIgnored) {
  FramePipeline pipeline(TestSetup(cam_));
  VoteGrid by_pipeline, by_hand;
  auto stats = pipeline.IntegrateSonar({1.5, 2.0, 0.7}, pose_, by_pipeline);
  ASSERT_TRUE(stats) << stats.error().message;
  EXPECT_GT(stats->free_cells, 0);
  EXPECT_GT(stats->occupied_cells, 0);
  const std::vector<SonarReading> readings = {{{0.2, 0.0, 0.0}, 1.5}, {{0.0, 0.2, 1.5}, 2.0}};
  auto expected = IntegrateSonar(readings, pose_, SonarVoteOptions{}, by_hand);
  ASSERT_TRUE(expected);
  EXPECT_EQ(stats->free_cells, expected->free_cells);
  EXPECT_EQ(stats->occupied_cells, expected->occupied_cells);
  EXPECT_EQ(AllVotes(by_pipeline), AllVotes(by_hand));
}

TEST_F(FramePipelineTest, AFrameVotesItsMaskThenItsSonar) {
  FramePipeline pipeline(TestSetup(cam_));
  VoteGrid by_pipeline, by_steps;
  PipelineFrame frame;
  frame.floor_mask = CorridorMask(cam_);
  frame.T_map_base = pose_;
  frame.sonar_ranges_m = {1.5, 2.0};
  auto votes = pipeline.AddFrame(frame, by_pipeline);
  ASSERT_TRUE(votes) << votes.error().message;
  EXPECT_GT(votes->sonar.free_cells, 0);
  ASSERT_TRUE(pipeline.IntegrateMask(frame.floor_mask, pose_, by_steps));
  ASSERT_TRUE(pipeline.IntegrateSonar(frame.sonar_ranges_m, pose_, by_steps));
  EXPECT_EQ(AllVotes(by_pipeline), AllVotes(by_steps));
}

TEST_F(FramePipelineTest, WithoutSonarOptionsTheSonarVotesNothing) {
  FramePipelineSetup setup = TestSetup(cam_);
  setup.sonar.reset();
  FramePipeline pipeline(setup);
  EXPECT_FALSE(pipeline.votes_sonar());
  VoteGrid grid;
  auto stats = pipeline.IntegrateSonar({1.5, 2.0}, pose_, grid);
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->free_cells + stats->occupied_cells, 0);
  EXPECT_TRUE(grid.AllocatedBounds().empty());
}

TEST_F(FramePipelineTest, AMasksOnlyPipelineIntegratesMasks) {
  FramePipelineSetup setup = TestSetup(cam_);
  setup.segmentation.reset();
  FramePipeline pipeline(setup);
  EXPECT_FALSE(pipeline.segments());
  VoteGrid grid;
  PipelineFrame frame;
  frame.floor_mask = CorridorMask(cam_);
  auto votes = pipeline.AddFrame(frame, grid);
  ASSERT_TRUE(votes) << votes.error().message;
  EXPECT_GT(votes->camera.free_cells, 100);
}

TEST_F(FramePipelineTest, AMaskOfTheWrongSizeVotesNothing) {
  FramePipeline pipeline(TestSetup(cam_));
  VoteGrid grid;
  PipelineFrame frame;
  frame.floor_mask = cv::Mat(10, 10, CV_8UC1, cv::Scalar(255));
  frame.sonar_ranges_m = {1.5, 2.0};
  auto votes = pipeline.AddFrame(frame, grid);
  ASSERT_FALSE(votes);
  EXPECT_EQ(votes.error().code, ErrorCode::kInvalidArgument);
  EXPECT_TRUE(grid.AllocatedBounds().empty());  // nor the sonar, which comes after
}

TEST_F(FramePipelineTest, MakeRejectsInvalidOptions) {
  FramePipelineSetup bad_frame = TestSetup(cam_);
  bad_frame.frame.max_range_m = -1.0;
  auto a = FramePipeline::Make(bad_frame);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().code, ErrorCode::kInvalidArgument);

  FramePipelineSetup bad_profile = TestSetup(cam_);
  bad_profile.segmentation->profile = "no such profile";
  EXPECT_FALSE(FramePipeline::Make(bad_profile));

  FramePipelineSetup bad_resolution = TestSetup(cam_);
  bad_resolution.resolution_m = 0.0;
  EXPECT_FALSE(FramePipeline::Make(bad_resolution));

  auto good = FramePipeline::Make(TestSetup(cam_));
  ASSERT_TRUE(good) << good.error().message;
  EXPECT_EQ(good->integrator().resolution_m(), 0.05);
  EXPECT_EQ(good->segmentation().profile, "default");
}

}  // namespace
}  // namespace floornav::mapping
