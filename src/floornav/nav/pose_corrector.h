// The pose corrector (DESIGN §5): the corrections of T_map_odom made from each frame before it
// is integrated. Floor odometry replaces the odometry's motion since the previous frame when the
// floor texture measures it; the scan tracker matches the frame's obstacle feet against the
// obstacles mapped so far (live map plus reference); the wall-heading reference corrects the
// heading from the walls' directions; a yaw-rate gyro, when the robot has one, is fused with the
// wheel odometry before all of them (GyroFusion). While the robot is not localized, the tracker and
// the floor odometry correct the local map's frame (T_local_odom) instead. Gate() says why a frame
// is not matched; the tracker's own result says why a match was refused.
#pragma once

#include <opencv2/core.hpp>
#include <string_view>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/nav/floor_odometry.h"
#include "floornav/nav/scan_tracker.h"
#include "floornav/nav/wall_heading.h"
#include "floornav/robot/robot_base.h"

namespace floornav::nav {

struct NavigatorTimings;

// A yaw-rate gyro fused with the wheel odometry (robot::Odometry::gyro_yaw_rad), before
// anything else sees the odometry: the heading change of each cycle is the gyro's, less its
// bias (blended with the wheels' by wheel_weight), the translation the wheels'. The bias is
// learnt while the wheels stand still (a zero-rate update: the mean of the first
// bias_time_constant_s of still readings, then a running mean of that time constant), so a
// robot that stands still for a few seconds after power-up starts with its bias known.
// The floor odometry, the tracker and the wall axis then correct the fused odometry as they
// correct the wheels' alone. Without a gyro reading the odometry passes unchanged.
struct GyroFusionOptions {
  bool enabled = true;        // use a gyro when the odometry carries one
  double wheel_weight = 0.0;  // the wheels' share of the heading change while moving
  double bias_time_constant_s = 5.0;
  // The wheels stand still: speed and turn rate below these.
  double still_linear_mps = 0.002;
  double still_angular_radps = 0.002;
};
Expected<void> Validate(const GyroFusionOptions& o);

template <class V>
void VisitFields(GyroFusionOptions& o, V& v) {
  v("enabled", o.enabled);
  v("wheel_weight", o.wheel_weight);
  v("bias_time_constant_s", o.bias_time_constant_s);
  v("still_linear_mps", o.still_linear_mps);
  v("still_angular_radps", o.still_angular_radps);
}

class GyroFusion {
 public:
  explicit GyroFusion(const GyroFusionOptions& options) : options_(options) {}
  // This cycle's odometry with the fused heading (the fused pose keeps its own frame, equal to
  // the wheels' until the first gyro reading is used; after that, a reading without a gyro
  // adds the wheels' motion to it). A reading that is not finite passes as it is.
  robot::Odometry Fuse(const robot::Odometry& wheels);
  double bias_radps() const { return bias_; }

 private:
  GyroFusionOptions options_;
  bool have_prev_ = false;
  bool fusing_ = false;  // a gyro reading was used: the fused pose has its own history
  robot::Odometry prev_;
  Pose2 fused_;
  double bias_ = 0.0;
  double still_s_ = 0.0;  // time the wheels stood still with a gyro reading
};

// The navigator's pose frames: odometry, the map->odom correction, and the local map's frame
// against odometry (identity until the tracker corrects it while localizing, then kept rigid to
// the map frame).
struct PoseFrames {
  Pose2 T_map_odom;
  Pose2 T_odom_base;
  Pose2 T_map_base;  // T_map_odom * T_odom_base
  Pose2 T_local_odom;

  // Moves the map->odom correction so that the base stands at T_map_base_new; the local map
  // stays rigid to the map frame.
  void MoveBase(const Pose2& T_map_base_new);
};

// What a frame's corrections depend on besides the frame.
struct CorrectionInputs {
  bool localized = true;
  const mapping::VoteGrid* live = nullptr;            // map frame
  const mapping::VoteGrid* local = nullptr;           // odom frame (with a reference map)
  const mapping::OccupancyGrid* reference = nullptr;  // nullptr: none
  double odom_linear_mps = 0.0;
  double odom_angular_radps = 0.0;
  bool blocked = false;          // the safety governor holds a front block
  bool front_near_stop = false;  // the sonar finds the front closer than the stop distance
  bool front_near_turn = false;  // ... closer than tracking.min_front_clearance_m
};

// Which corrections a frame gets, and why the tracker's is not (nullptr when it is).
struct CorrectionGate {
  bool track = false;
  bool walls = false;
  const char* no_track_reason = nullptr;
};

class PoseCorrector {
 public:
  PoseCorrector(const camera::FloorCamera& camera, const TrackingOptions& tracking,
                const WallHeadingOptions& wall_heading, const FloorOdometryOptions& floor_odometry,
                const GyroFusionOptions& gyro = {});

  // The cycle's odometry with the gyro fused in (GyroFusion), before the navigator takes it.
  robot::Odometry FuseGyro(const robot::Odometry& wheels) { return gyro_.Fuse(wheels); }

  // Floor odometry of a frame (`image`, its floor `mask`) taken at pose.T_odom_base, applied to
  // `pose` (map frame when localized, else the local map's). `facing_obstacle`: the patch may
  // hold the obstacle, seen as floor: only the rotation is taken (the image motion of a turn
  // does not depend on the depth of what is seen, that of a translation does).
  void MeasureFloorMotion(const cv::Mat& image, const cv::Mat& mask, bool facing_obstacle,
                          bool localized, PoseFrames& pose, NavigatorTimings& timings);
  // Pose tracking, then the wall-heading reference, of the frame's `mask`; corrects `pose`.
  void CorrectFrame(const cv::Mat& mask, const mapping::FrameIntegrator& integrator,
                    const CorrectionInputs& in, PoseFrames& pose, NavigatorTimings& timings);
  // The corrections `in` allows (CorrectFrame's first step).
  CorrectionGate Gate(const CorrectionInputs& in) const;

  const TrackResult& last_track() const { return last_track_; }
  const WallHeadingResult& last_wall_heading() const { return last_wall_heading_; }
  const FloorMotion& last_floor_motion() const { return last_floor_motion_; }

 private:
  void TrackMap(const std::vector<Point2>& points, const CorrectionInputs& in, PoseFrames& pose,
                NavigatorTimings& timings);
  void TrackLocal(const std::vector<Point2>& points, const CorrectionInputs& in, PoseFrames& pose,
                  NavigatorTimings& timings);
  void CorrectHeading(const std::vector<Point2>& points, PoseFrames& pose,
                      NavigatorTimings& timings);
  bool AgreeingLargeCorrection(const TrackResult& r);

  TrackingOptions tracking_options_;
  WallHeadingOptions wall_options_;
  FloorOdometryOptions floor_options_;
  ScanTracker tracker_;
  WallHeading wall_heading_;
  FloorOdometry floor_odometry_;
  GyroFusion gyro_;
  Pose2 floor_prev_odom_;        // T_odom_base at the floor odometry's previous frame
  int large_corrections_ = 0;    // AgreeingLargeCorrection's count of agreeing refused matches
  Pose2 last_large_correction_;  // ... and the last one's correction (base_link)
  TrackResult last_track_;
  WallHeadingResult last_wall_heading_;
  FloorMotion last_floor_motion_;
};

}  // namespace floornav::nav
