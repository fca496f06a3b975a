// Per-frame cost and accuracy of the floor visual odometry (floor_odometry.h), against the
// straightforward OpenCV way of measuring the same motion: warp the floor patch to a bird's-eye
// image, ORB features, brute-force matching, a RANSAC similarity. Both see the same frames of
// the office world while the base turns in place at 0.6 rad/s (0.12 rad per frame, the case
// the floor odometry exists for: wheel odometry is ~1-3% wrong in every turn in place), and
// both report how often they give a motion and how far its rotation is from the truth.
//
// The frames are rendered once, before timing. The benchmark walks them forward and back
// (0, 1, ..., 19, 18, ..., 0, 1, ...), so every timed iteration is one full measurement between
// two consecutive frames (there is no "first frame" after a wrap-around); on the way back the
// base appears to turn the other way.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "floornav/nav/floor_odometry.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::nav {
namespace {

struct Frame {
  cv::Mat bgr;
  cv::Mat floor_mask;   // ground-truth floor labels, 255 = floor
  Pose2 true_prev_cur;  // the true motion since the previous frame
};

struct Turn {
  std::vector<Frame> frames;
  camera::FloorCamera camera;
};

// 20 frames turning in place in the middle of the south-west room (as floor_odometry_test):
// speckled floor, camera noise and blur, no people, exact odometry in the simulator.
const Turn& OfficeTurn() {
  static const Turn turn = [] {
    Turn t;
    sim::World world = sim::MakeOfficeWorld();
    world.people.clear();
    world.start = {4.0, 3.5, 0.3};
    sim::SimulatorOptions so;
    so.odometry = {};
    sim::Simulator simulator(world, so);
    t.camera = simulator.TrueCamera();
    Pose2 prev = simulator.TruePose();
    for (int i = 0; i < 20; ++i) {
      Frame f;
      f.bgr = simulator.Capture()->bgr;
      f.floor_mask = simulator.LastRender().labels == sim::kLabelFloor;
      f.true_prev_cur = Inverse(prev) * simulator.TruePose();
      prev = simulator.TruePose();
      t.frames.push_back(std::move(f));
      (void)simulator.SetVelocity(0.0, 0.6);
      simulator.Step(FromSeconds(0.2));
    }
    return t;
  }();
  return turn;
}

// The forward-and-back walk over n frames: step k (k >= 1) goes from frame Index(k - 1) to
// frame Index(k).
std::size_t Index(std::size_t k, std::size_t n) {
  const std::size_t period = 2 * (n - 1);
  const std::size_t m = k % period;
  return m < n ? m : period - m;
}

// The true motion from frame `from` to frame `to` (neighbours).
Pose2 TrueMotion(const Turn& t, std::size_t from, std::size_t to) {
  return to > from ? t.frames[to].true_prev_cur : Inverse(t.frames[from].true_prev_cur);
}

// Odometry with the systematic error of an uncalibrated base (as floor_odometry_test).
Pose2 BadOdometry(const Pose2& truth) { return {truth.x, truth.y, truth.yaw_rad * 1.03 + 0.004}; }

struct Accuracy {
  int steps = 0;
  int accepted = 0;
  double sum_abs_yaw = 0.0;  // rad, over accepted steps
  double max_abs_yaw = 0.0;
  double sum_xy = 0.0;  // m, over accepted steps

  void Add(bool ok, const Pose2& measured, const Pose2& truth) {
    ++steps;
    if (!ok) return;
    ++accepted;
    const double yaw = std::abs(AngleDifference(measured.yaw_rad, truth.yaw_rad));
    sum_abs_yaw += yaw;
    max_abs_yaw = std::max(max_abs_yaw, yaw);
    sum_xy += Distance(measured.translation(), truth.translation());
  }
  void Report(benchmark::State& state) const {
    const double n = accepted > 0 ? accepted : 1;
    state.counters["accepted"] = steps > 0 ? static_cast<double>(accepted) / steps : 0.0;
    state.counters["yaw_err_mrad"] = 1e3 * sum_abs_yaw / n;
    state.counters["yaw_err_max_mrad"] = 1e3 * max_abs_yaw;
    state.counters["xy_err_mm"] = 1e3 * sum_xy / n;
  }
};

// FloorOdometry::Observe per frame: grayscale, image pyramid, patch sampling, Gauss-Newton
// alignment against the previous frame's patch (from the odometry's motion, coarse to fine),
// acceptance tests. The argument is FloorOdometryOptions::levels (1: the fine patch only).
void BM_FloorOdometry(benchmark::State& state) {
  const Turn& t = OfficeTurn();
  const std::size_t n = t.frames.size();
  FloorOdometryOptions options;
  options.enabled = true;
  options.levels = static_cast<int>(state.range(0));
  FloorOdometry vo(t.camera, options);
  (void)vo.Observe(t.frames[0].bgr, t.frames[0].floor_mask, {});  // the reference, untimed
  Accuracy accuracy;
  std::size_t k = 1;
  int iterations = 0;
  for (auto _ : state) {
    const std::size_t from = Index(k - 1, n), to = Index(k, n);
    const Pose2 truth = TrueMotion(t, from, to);
    const FloorMotion m = vo.Observe(t.frames[to].bgr, t.frames[to].floor_mask, BadOdometry(truth));
    benchmark::DoNotOptimize(m);
    accuracy.Add(m.accepted, m.T_prev_cur, truth);
    iterations += m.iterations;
    ++k;
  }
  accuracy.Report(state);
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(k - 1);
}
BENCHMARK(BM_FloorOdometry)
    ->Name("floor_odometry.observe_768x512")
    ->ArgName("levels")
    ->Arg(1)
    ->Arg(3)
    ->Unit(benchmark::kMillisecond);

// The OpenCV peer, on the same floor patch as FloorOdometryOptions' defaults (x in
// [near_m, far_m], |y| <= half_width_m, cell_m per pixel in base_link). Bird's-eye pixel
// (u, v) = (col, row) of FloorOdometry's patch: row r <-> x = near + (r + 0.5) cell,
// col c <-> y = half_width - (c + 0.5) cell; that map A is a rotation by 90 degrees plus a
// scale, so a base motion is a similarity of the bird's-eye image with the same rotation.
class OrbPeer {
 public:
  // `fast_threshold`: ORB's FAST corner threshold (gray levels; OpenCV's default is 20).
  OrbPeer(const camera::FloorCamera& camera, int fast_threshold, const FloorOdometryOptions& o = {})
      : orb_(cv::ORB::create()), matcher_(cv::NORM_HAMMING, /*crossCheck=*/true) {
    orb_->setFastThreshold(fast_threshold);
    size_ = cv::Size(static_cast<int>(std::lround(2 * o.half_width_m / o.cell_m)),
                     static_cast<int>(std::lround((o.far_m - o.near_m) / o.cell_m)));
    // p_base = A^-1 [u, v, 1]: x = near + (v + 0.5) cell, y = half_width - (u + 0.5) cell.
    base_from_bird_ = (cv::Mat_<double>(3, 3) << 0, o.cell_m, o.near_m + 0.5 * o.cell_m, -o.cell_m,
                       0, o.half_width_m - 0.5 * o.cell_m, 0, 0, 1);
    bird_from_base_ = base_from_bird_.inv();
    // pixel ~ H_image_floor * T_floor_base * p_base (BaseToPixel; no lens in the simulator).
    const Pose2 T_floor_base = Inverse(camera.T_base_floor);
    const double c = std::cos(T_floor_base.yaw_rad), s = std::sin(T_floor_base.yaw_rad);
    const cv::Mat T =
        (cv::Mat_<double>(3, 3) << c, -s, T_floor_base.x, s, c, T_floor_base.y, 0, 0, 1);
    cv::Mat H(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) H.at<double>(r, col) = camera.H_image_floor(r, col);
    image_from_bird_ = H * T * base_from_bird_;
  }

  // One frame: the motion of the base since the previous frame (nullopt on the first frame or
  // when the estimate fails).
  std::optional<Pose2> Observe(const cv::Mat& bgr, const cv::Mat& floor_mask) {
    cv::Mat gray, bird, bird_mask;
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    cv::warpPerspective(gray, bird, image_from_bird_, size_,
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, 0);
    // Outside the image the mask warps to 0 as well: features only on floor seen in the frame.
    cv::warpPerspective(floor_mask, bird_mask, image_from_bird_, size_,
                        cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, 0);
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    orb_->detectAndCompute(bird, bird_mask, keypoints, descriptors);
    std::optional<Pose2> motion;
    if (have_prev_ && !descriptors.empty() && !prev_descriptors_.empty()) {
      std::vector<cv::DMatch> matches;
      matcher_.match(descriptors, prev_descriptors_, matches);  // query = current frame
      std::vector<cv::Point2f> cur, prev;
      for (const cv::DMatch& m : matches) {
        cur.push_back(keypoints[m.queryIdx].pt);
        prev.push_back(prev_keypoints_[m.trainIdx].pt);
      }
      if (cur.size() >= 3) {
        // The floor is fixed: p_prev = T_prev_cur * p_cur, so bird_prev = S * bird_cur with
        // S = A T_prev_cur A^-1.
        std::vector<std::uint8_t> inliers;
        const cv::Mat S = cv::estimateAffinePartial2D(cur, prev, inliers, cv::RANSAC, 3.0);
        int n_inliers = 0;
        for (std::uint8_t in : inliers) n_inliers += in != 0;
        if (!S.empty() && n_inliers >= kMinInliers) {
          cv::Mat S3 = cv::Mat::eye(3, 3, CV_64F);
          S.copyTo(S3.rowRange(0, 2));
          const cv::Mat T = base_from_bird_ * S3 * bird_from_base_;
          motion = Pose2{T.at<double>(0, 2), T.at<double>(1, 2),
                         std::atan2(T.at<double>(1, 0), T.at<double>(0, 0))};
        }
      }
    }
    prev_keypoints_ = std::move(keypoints);
    prev_descriptors_ = descriptors;
    have_prev_ = true;
    return motion;
  }

 private:
  static constexpr int kMinInliers = 10;
  cv::Ptr<cv::ORB> orb_;
  cv::BFMatcher matcher_;
  cv::Size size_;
  cv::Mat base_from_bird_, bird_from_base_, image_from_bird_;
  std::vector<cv::KeyPoint> prev_keypoints_;
  cv::Mat prev_descriptors_;
  bool have_prev_ = false;
};

// The whole per-frame work of the peer: bird's-eye warp (image and mask), ORB detection and
// description (OpenCV's defaults: 500 features, 8 levels), cross-checked Hamming matching against
// the previous frame, RANSAC similarity (3 px = 15 mm), conversion to the base's motion. It gets no
// odometry. The argument is the FAST threshold: at OpenCV's default 20 the simulator's speckled
// floor (a few gray levels of contrast once warped) gives no corners at all, so the peer is also
// run at 4, where it finds ~200 features a frame and succeeds on every frame (lower thresholds
// were measured no more accurate, and slower).
void BM_OpenCvOrbPeer(benchmark::State& state) {
  const Turn& t = OfficeTurn();
  const std::size_t n = t.frames.size();
  OrbPeer peer(t.camera, static_cast<int>(state.range(0)));
  (void)peer.Observe(t.frames[0].bgr, t.frames[0].floor_mask);  // the reference, untimed
  Accuracy accuracy;
  std::size_t k = 1;
  for (auto _ : state) {
    const std::size_t from = Index(k - 1, n), to = Index(k, n);
    const std::optional<Pose2> m = peer.Observe(t.frames[to].bgr, t.frames[to].floor_mask);
    benchmark::DoNotOptimize(m);
    accuracy.Add(m.has_value(), m.value_or(Pose2{}), TrueMotion(t, from, to));
    ++k;
  }
  accuracy.Report(state);
}
BENCHMARK(BM_OpenCvOrbPeer)
    ->Name("floor_odometry.opencv_orb_peer")
    ->ArgName("fast_threshold")
    ->Arg(20)
    ->Arg(4)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace floornav::nav
