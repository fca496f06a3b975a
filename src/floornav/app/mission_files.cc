#include "floornav/app/mission_files.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "floornav/core/file_util.h"
#include "floornav/core/json_text.h"
#include "floornav/core/log.h"
#include "floornav/mapping/map_image.h"
#include "floornav/mapping/map_io.h"

namespace floornav::app {

namespace {

// A CSV field: quoted (with doubled quotes) when it holds a comma, a quote or a line break.
std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// A world's name as a file name part: letters, digits and '-'; anything else '_'.
std::string FileNamePart(std::string name) {
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';
  return name;
}

// The trajectories of the picture, thinned to points 5 cm apart; the estimated one leaves out
// the cycles spent localizing (the robot was kidnapped, its estimate meant nothing).
void AddTrajectories(const std::vector<eval::TrajectoryRow>& rows, mapping::MapDrawing& d) {
  for (const auto& r : rows) {
    if (d.true_trajectory.empty() ||
        Distance(d.true_trajectory.back().translation(), r.true_pose.translation()) > 0.05)
      d.true_trajectory.push_back(r.true_pose);
  }
  for (const auto& r : rows) {
    if (r.mode == nav::Mode::kLocalizing) continue;
    if (d.estimated_trajectory.empty() ||
        Distance(d.estimated_trajectory.back().translation(), r.estimated.translation()) > 0.05)
      d.estimated_trajectory.push_back(r.estimated);
  }
}

}  // namespace

cv::Mat DrawMissionMap(const eval::RunPicture& picture,
                       const std::vector<std::vector<Point2>>& people) {
  const mapping::OccupancyGrid& grid = picture.map;
  const auto& paths = picture.paths;
  mapping::MapDrawing d;
  AddTrajectories(picture.rows, d);
  d.goals = picture.goals;
  d.robot = picture.robot;
  d.robot_radius_m = picture.robot_radius_m;
  const int cells = std::max(grid.width(), grid.height());
  d.scale = std::clamp(1600 / std::max(1, cells), 1, 4);
  if (!paths.empty()) d.path = paths.back();
  cv::Mat image = mapping::RenderMapImage(grid, d);
  // The people's closed loops in teal.
  for (const std::vector<Point2>& loop : people) {
    std::vector<cv::Point> pts;
    for (Point2 p : loop) {
      const Point2 q = mapping::MapToImagePixel(grid.geometry(), d.scale, p);
      pts.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    }
    if (pts.size() >= 2) cv::polylines(image, pts, true, cv::Scalar(160, 160, 0), 1, cv::LINE_AA);
  }
  // Earlier phases' planned paths in a lighter blue.
  for (std::size_t i = 0; i + 1 < paths.size(); ++i) {
    std::vector<cv::Point> pts;
    for (Point2 p : paths[i]) {
      const Point2 q = mapping::MapToImagePixel(grid.geometry(), d.scale, p);
      pts.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    }
    if (pts.size() >= 2)
      cv::polylines(image, pts, false, cv::Scalar(230, 160, 60), std::max(1, d.scale / 2),
                    cv::LINE_AA);
  }
  return image;
}

std::string TrajectoryCsv(const std::vector<eval::TrajectoryRow>& rows) {
  std::string out =
      "time_s,phase,true_x,true_y,true_yaw,est_x,est_y,est_yaw,cmd_linear_mps,cmd_angular_radps,"
      "mode,track_yaw_correction,floor_yaw_correction,wall_yaw_correction,floor_refusal,status\n";
  auto correction = [](double v) { return std::isfinite(v) ? fmt::format("{:.5f}", v) : ""; };
  for (const auto& r : rows) {
    out += fmt::format(
        "{:.2f},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f},{},{},{},{},{},{}\n",
        r.time_s, r.phase, r.true_pose.x, r.true_pose.y, r.true_pose.yaw_rad, r.estimated.x,
        r.estimated.y, r.estimated.yaw_rad, r.command.linear_mps, r.command.angular_radps,
        nav::ToString(r.mode), correction(r.track_yaw_correction),
        correction(r.floor_yaw_correction), correction(r.wall_yaw_correction), r.floor_refusal,
        CsvField(r.status));
  }
  return out;
}

cv::Mat DrawCoverageCurve(const eval::ExplorationReport& e) {
  constexpr int kW = 640, kH = 400, kLeft = 60, kRight = 20, kTop = 40, kBottom = 50;
  cv::Mat image(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  const double t_max = std::max(60.0, e.series.empty() ? 0.0 : e.series.back().time_s);
  const auto px = [&](double t, double c) {
    return cv::Point(kLeft + static_cast<int>(std::lround((kW - kLeft - kRight) * t / t_max)),
                     kH - kBottom - static_cast<int>(std::lround((kH - kTop - kBottom) * c)));
  };
  const cv::Scalar grey(200, 200, 200), black(0, 0, 0);
  const auto text = [&](const std::string& s, cv::Point p, double scale = 0.45) {
    cv::putText(image, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, black, 1, cv::LINE_AA);
  };
  for (int k = 0; k <= 10; k += 2) {
    cv::line(image, px(0, k / 10.0), px(t_max, k / 10.0), grey, 1);
    text(fmt::format("{}%", 10 * k), px(0, k / 10.0) + cv::Point(-45, 5));
  }
  const double tick = t_max > 1200 ? 300 : t_max > 300 ? 120 : 30;
  for (double t = 0; t <= t_max + 1e-9; t += tick) {
    cv::line(image, px(t, 0), px(t, 1), grey, 1);
    text(fmt::format("{:.0f}", t), px(t, 0) + cv::Point(-10, 20));
  }
  text("simulated time (s)", {kW / 2 - 60, kH - 10});
  cv::line(image, px(0, 0.95), px(t_max, 0.95), cv::Scalar(120, 200, 120), 1, cv::LINE_AA);
  std::vector<cv::Point> curve;
  for (const auto& c : e.series) curve.push_back(px(c.time_s, c.coverage));
  if (curve.size() >= 2)
    cv::polylines(image, curve, false, cv::Scalar(200, 90, 30), 2, cv::LINE_AA);
  text(fmt::format("reachable floor mapped ({}): {:.1f}% of {:.0f} m2, {:.1f} m driven", e.strategy,
                   100.0 * e.coverage, e.reachable_m2, e.distance_m),
       {kLeft, 25}, 0.5);
  return image;
}

std::string RobotSensorsCsv(const std::vector<eval::RobotSensorRow>& rows) {
  std::size_t sonars = 0;
  for (const auto& r : rows) sonars = std::max(sonars, r.sonar_m.size());
  std::string out = "time_s,link_up,odom_x,odom_y,odom_yaw,odom_linear_mps,odom_angular_radps";
  for (std::size_t i = 0; i < sonars; ++i) out += fmt::format(",sonar_{}", i);
  out += "\n";
  for (const auto& r : rows) {
    const Pose2& p = r.odometry.T_odom_base;
    out += fmt::format("{:.2f},{},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f}", r.time_s, r.link_up ? 1 : 0,
                       p.x, p.y, p.yaw_rad, r.odometry.linear_mps, r.odometry.angular_radps);
    for (std::size_t i = 0; i < sonars; ++i)
      out += i < r.sonar_m.size() ? fmt::format(",{:.3f}", r.sonar_m[i]) : ",";
    out += "\n";
  }
  return out;
}

Expected<void> WriteMissionFiles(const std::string& out_dir, const eval::MissionRun& run) {
  if (auto ok = EnsureDirectory(out_dir); !ok) return ok;
  const std::string dir = out_dir + "/";
  if (auto ok = mapping::SaveMapImage(DrawMissionMap(run.picture), dir + "map.png"); !ok) return ok;
  if (run.report.exploration) {
    const cv::Mat curve = DrawCoverageCurve(*run.report.exploration);
    if (auto ok = mapping::SaveMapImage(curve, dir + "coverage.png"); !ok) return ok;
  }
  return WriteMissionState(out_dir, run);
}

Expected<void> WriteMissionState(const std::string& out_dir, const eval::MissionRun& run) {
  if (auto ok = EnsureDirectory(out_dir); !ok) return ok;
  const std::string dir = out_dir + "/";
  if (auto ok = mapping::SaveRosMap(run.picture.map, dir + "map.yaml"); !ok) return ok;
  if (auto ok = WriteFileAtomic(dir + "trajectory.csv", TrajectoryCsv(run.picture.rows)); !ok)
    return ok;
  return WriteFileAtomic(dir + "report.json", JsonText(eval::ToJson(run.report), 2) + "\n");
}

AutosaveWriter::AutosaveWriter(std::string dir)
    : dir_(std::move(dir)), thread_([this] { Loop(); }) {}

AutosaveWriter::~AutosaveWriter() { Finish(); }

void AutosaveWriter::Save(eval::MissionRun so_far) {
  {
    const std::lock_guard lock(mutex_);
    if (finishing_) return;
    pending_ = std::move(so_far);
  }
  wake_.notify_one();
}

void AutosaveWriter::Finish() {
  {
    const std::lock_guard lock(mutex_);
    finishing_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

int AutosaveWriter::saves_written() const {
  const std::lock_guard lock(mutex_);
  return written_;
}

void AutosaveWriter::Loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return pending_ || finishing_; });
    if (!pending_) return;  // finishing, nothing left to write
    const eval::MissionRun run = std::move(*pending_);
    pending_.reset();
    lock.unlock();
    const auto ok = WriteMissionState(dir_, run);
    lock.lock();
    if (ok) {
      ++written_;
    } else if (!warned_) {
      spdlog::warn("autosave into {} failed (the run goes on): {}", dir_, ok.error().ToString());
      warned_ = true;
    }
  }
}

Expected<void> WriteRobotMissionFiles(const std::string& out_dir,
                                      const eval::RobotMissionRun& run) {
  if (auto ok = EnsureDirectory(out_dir); !ok) return ok;
  const std::string dir = out_dir + "/";
  if (auto ok = mapping::SaveRosMap(run.map, dir + "map.yaml"); !ok) return ok;
  mapping::MapDrawing d;
  d.estimated_trajectory = run.trajectory;
  d.path = run.path;
  d.goals = run.goals;
  d.robot = run.robot;
  d.robot_radius_m = run.robot_radius_m;
  if (auto ok = mapping::SaveMapImage(mapping::RenderMapImage(run.map, d), dir + "map.png"); !ok)
    return ok;
  if (auto ok = WriteFileAtomic(dir + "trajectory.csv", TrajectoryCsv(run.rows)); !ok) return ok;
  if (auto ok = WriteFileAtomic(dir + "robot_sensors.csv", RobotSensorsCsv(run.sensors)); !ok)
    return ok;
  return WriteFileAtomic(dir + "report.json", JsonText(eval::ToJson(run.report), 2) + "\n");
}

eval::AcceptanceOutputs AcceptanceFiles(const std::string& dir) {
  eval::AcceptanceOutputs outputs;
  outputs.missed_goal = [dir](const std::string& world, int goal_number,
                              const eval::RunPicture& picture) {
    return mapping::SaveMapImage(
        DrawMissionMap(picture),
        fmt::format("{}/missed-{}-goal{}.png", dir, FileNamePart(world), goal_number));
  };
  outputs.world_done = [dir](const std::string& world, const eval::RunPicture& picture,
                             const std::vector<std::vector<Point2>>& people) -> Expected<void> {
    const std::string file = FileNamePart(world);
    if (auto ok =
            mapping::SaveMapImage(DrawMissionMap(picture, people), dir + "/map-" + file + ".png");
        !ok)
      return ok;
    return WriteFileAtomic(dir + "/trajectory-" + file + ".csv", TrajectoryCsv(picture.rows));
  };
  return outputs;
}

}  // namespace floornav::app
