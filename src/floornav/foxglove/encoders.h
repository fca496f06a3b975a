// Pure functions from floornav's types to Foxglove well-known messages, JSON-encoded (the
// schemas are in schemas.h). Frames: "map", "odom", "base_link", "camera" (the camera's optical
// frame: x right, y down, z forward), "base_link_truth" (the simulator's true pose). Times are
// session seconds.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "floornav/camera/floor_camera.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/planning/planner.h"
#include "floornav/robot/robot_base.h"

namespace floornav::nav {
struct ExplorePicture;  // floornav/nav/explorer.h
}  // namespace floornav::nav

namespace floornav::foxglove {

// Nanoseconds for MCAP log times and WebSocket message timestamps (negative clamps to 0).
std::uint64_t ToNanoseconds(double time_s);

struct Transform3 {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
};
Transform3 ToTransform3(const Pose2& pose);
// The camera's optical frame in base_link, recovered from the floor homography and the camera
// matrix K (H ~ K [r1 r2 t] for floor points; then T_base_floor). kInvalidArgument when H and
// K do not describe a camera (singular, non-finite).
Expected<Transform3> CameraInBase(const camera::FloorCamera& camera, const Eigen::Matrix3d& K);

// foxglove.Grid in `frame_id`: one uint8 field "occupancy", 0 free, 50 unknown, 100 occupied,
// row 0 at the grid's origin (the bottom), so a gradient from white to black shows it as a map.
std::string EncodeGrid(const mapping::OccupancyGrid& grid, double time_s,
                       std::string_view frame_id = "map");

// foxglove.FrameTransform: `child` expressed in `parent` (T_parent_child).
std::string EncodeFrameTransform(std::string_view parent, std::string_view child,
                                 const Transform3& T_parent_child, double time_s);

// JPEG bytes of an 8-bit image (1 or 3 channels, BGR). kInvalidArgument for an empty or
// non-8-bit image; quality in [1, 100].
Expected<std::string> EncodeJpeg(const cv::Mat& image, int quality);
// foxglove.CompressedImage around already-compressed bytes.
std::string EncodeCompressedImage(std::string_view bytes, std::string_view frame_id, double time_s,
                                  std::string_view format = "jpeg");
// PNG bytes of a mask (8-bit, 1 channel; non-zero = set) as a 1-bit image, white where set:
// lossless, and smaller and faster than a JPEG of it. kInvalidArgument for another image.
Expected<std::string> EncodeMaskPng(const cv::Mat& mask);

// foxglove.CameraCalibration: plumb_bob with `distortion` (k1, k2, p1, p2[, k3]; empty: none),
// R = I and P = [K | 0] (a monocular camera).
std::string EncodeCameraCalibration(int width_px, int height_px, const Eigen::Matrix3d& K,
                                    const std::vector<double>& distortion,
                                    std::string_view frame_id, double time_s);

// foxglove.LaserScan in base_link of a sonar ring: each transducer's echo point, seen from the
// robot's centre, lands in one of `bins` equal bearings over [-pi, pi); a bin that no
// transducer falls into has range 0, and readings at max range (no echo) are left out as well.
std::string EncodeSonar(const robot::SonarScan& scan,
                        const std::vector<robot::SonarTransducer>& layout, double time_s,
                        int bins = 360);

struct Rgba {
  double r = 1, g = 1, b = 1, a = 1;
};
// foxglove.SceneUpdate with one entity `id`: the points as a line strip in `frame_id`, z
// slightly above the floor. An empty list sends an entity without lines (clears the drawing).
std::string EncodePolyline(std::string_view id, const std::vector<Point2>& points, Rgba color,
                           double thickness_m, double time_s, std::string_view frame_id = "map");
// The planner's grown obstacles as flat cubes, one per run of blocked cells along a row.
std::string EncodeGrownObstacles(const planning::CSpaceGrid& cspace, double time_s);
// The visibility graph's links as one line list.
std::string EncodeVisibilityGraph(const std::vector<std::pair<Point2, Point2>>& links,
                                  double time_s);
// The exploration's picture as entity `exploration`: open frontier cells as opaque cyan flat
// cubes, those given up faint violet, unreachable viewpoints as small violet cubes, the chosen
// view as an orange sphere with a heading line and its camera footprint as a line loop. Null
// sends the entity empty (clears the drawing).
std::string EncodeExploration(const nav::ExplorePicture* picture, double time_s);

enum class LogLevel { kDebug = 1, kInfo = 2, kWarning = 3, kError = 4 };
// foxglove.Log from the navigator ("name" is the source, e.g. "navigator").
std::string EncodeLog(LogLevel level, std::string_view message, std::string_view name,
                      double time_s);

// A goal sent by a client as foxglove.PoseInFrame in the map frame: its position and yaw.
// kParse for malformed JSON or a frame other than "map" (or empty); kInvalidArgument for
// non-finite numbers.
Expected<Pose2> DecodeGoal(std::string_view pose_in_frame_json);

// Standard base64 (RFC 4648), for bytes fields in JSON messages.
std::string Base64(std::string_view bytes);

}  // namespace floornav::foxglove
