#include "floornav/camera/procedure.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "floornav/core/check.h"
#include "floornav/core/checked.h"
#include "floornav/core/limits.h"

namespace floornav::camera {

Expected<std::vector<Point2>> DetectTarget(const cv::Mat& image, const TargetDescription& target,
                                           const SquareDetectorOptions& options) {
  if (target.kind == TargetDescription::Kind::kChessboard) {
    return DetectChessboard(image, target.cols, target.rows);
  }
  auto square = DetectSquare(image, options);
  if (!square) return tl::unexpected(square.error());
  return std::vector<Point2>(square->vertices_px.begin(), square->vertices_px.end());
}

cv::Mat DrawTarget(const cv::Mat& image, const TargetDescription& target,
                   const std::vector<Point2>& points) {
  if (target.kind == TargetDescription::Kind::kSquare && points.size() == 4) {
    SquareDetection d;
    for (int i = 0; i < 4; ++i) d.vertices_px[i] = points[i];
    return DrawSquareDetection(image, d);
  }
  cv::Mat out;
  if (image.channels() == 1) {
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  } else {
    out = image.clone();
  }
  const int r = std::max(3, out.cols / 300);
  for (std::size_t i = 0; i < points.size(); ++i) {
    cv::circle(out, cv::Point(cvRound(points[i].x), cvRound(points[i].y)), r,
               i == 0 ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 200, 0), std::max(1, r / 2),
               cv::LINE_AA);
  }
  return out;
}

std::vector<Point2> UndistortPoints(const std::optional<LensModel>& lens,
                                    const std::vector<Point2>& pixels) {
  if (!lens) return pixels;
  std::vector<Point2> out;
  out.reserve(pixels.size());
  for (const auto& p : pixels) out.push_back(UndistortPixel(*lens, p));
  return out;
}

Expected<CameraFile> MakeFloorFile(int width_px, int height_px, const TargetDescription& target,
                                   const Phase1Result& phase1, const std::optional<LensModel>& lens,
                                   std::string date) {
  auto camera = MakeFloorCamera(width_px, height_px, phase1.H_image_floor, Pose2{});
  if (!camera) return tl::unexpected(camera.error());
  camera->lens = lens;
  CameraFile file;
  file.camera = *camera;
  file.target = target;
  file.has_floor_to_base = false;
  file.phase1 =
      Phase1Summary{static_cast<int>(phase1.view_reprojection_rms_px.size()), phase1.segment_rms_mm,
                    phase1.segment_max_mm, phase1.reprojection_rms_px, phase1.reprojection_max_px};
  file.date = std::move(date);
  return file;
}

Expected<std::vector<RobotView>> MakeRobotViews(const FloorCamera& floor,
                                                const std::vector<Pose2>& odometry,
                                                const std::vector<std::vector<Point2>>& pixels) {
  FLOORNAV_CHECK(odometry.size() == pixels.size());
  std::vector<RobotView> views;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    RobotView view{odometry[i], {}};
    for (const auto& p : pixels[i]) {
      auto f = PixelToFloor(floor, p);
      if (!f) {
        return MakeError(ErrorCode::kIllPosed,
                         "view {}: target point ({:.1f}, {:.1f}) lies above the horizon of the "
                         "floor calibration",
                         i, p.x, p.y);
      }
      view.points_floor.push_back(*f);
    }
    views.push_back(std::move(view));
  }
  return views;
}

CameraFile WithRobotCalibration(CameraFile file, const Phase2Result& phase2, int views,
                                std::string date) {
  file.camera.T_base_floor = phase2.T_base_floor;
  file.has_floor_to_base = true;
  file.phase2 = Phase2Summary{views,
                              phase2.spread_rms_mm,
                              phase2.spread_max_mm,
                              phase2.rotation_span_deg,
                              phase2.alpha_sigma_deg,
                              phase2.dx_sigma_mm,
                              phase2.dy_sigma_mm};
  file.date = std::move(date);
  return file;
}

nlohmann::json Phase1Json(const Phase1Result& r) {
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& s : r.segments) {
    segments.push_back({{"view", s.view},
                        {"from", s.from},
                        {"to", s.to},
                        {"true_m", s.true_m},
                        {"error_mm", s.error_mm}});
  }
  std::vector<double> H(9);
  for (int i = 0; i < 9; ++i) H[i] = r.H_image_floor(i / 3, i % 3);
  return {{"images", r.view_reprojection_rms_px.size()},
          {"H_image_floor", H},
          {"segment_rms_mm", r.segment_rms_mm},
          {"segment_max_mm", r.segment_max_mm},
          {"reprojection_rms_px", r.reprojection_rms_px},
          {"reprojection_max_px", r.reprojection_max_px},
          {"view_reprojection_rms_px", r.view_reprojection_rms_px},
          {"first_view_dlt_reprojection_rms_px", r.dlt_reprojection_rms_px},
          {"segments", segments}};
}

nlohmann::json Phase2Json(const Phase2Result& r) {
  return {{"alpha_rad", r.T_base_floor.yaw_rad},
          {"alpha_deg", RadToDeg(r.T_base_floor.yaw_rad)},
          {"dx_m", r.T_base_floor.x},
          {"dy_m", r.T_base_floor.y},
          {"alpha_sigma_deg", r.alpha_sigma_deg},
          {"dx_sigma_mm", r.dx_sigma_mm},
          {"dy_sigma_mm", r.dy_sigma_mm},
          {"spread_rms_mm", r.spread_rms_mm},
          {"spread_max_mm", r.spread_max_mm},
          {"point_spread_mm", r.point_spread_mm},
          {"rotation_span_deg", r.rotation_span_deg},
          {"view_spread_mm", r.view_spread_mm},
          {"heading_correction_deg", r.heading_correction_deg},
          {"step_length_correction_mm", r.step_length_correction_mm},
          {"dropped_views", r.dropped_views},
          {"target_odom", {r.target_odom.x, r.target_odom.y}}};
}

nlohmann::json CameraFileJson(const CameraFile& f) {
  std::vector<double> H(9), G(9);
  for (int i = 0; i < 9; ++i) {
    H[i] = f.camera.H_image_floor(i / 3, i % 3);
    G[i] = f.camera.H_floor_image(i / 3, i % 3);
  }
  nlohmann::json j = {{"image_width", f.camera.width_px},
                      {"image_height", f.camera.height_px},
                      {"target", Describe(f.target)},
                      {"H_image_floor", H},
                      {"H_floor_image", G},
                      {"has_intrinsics", f.camera.lens.has_value()},
                      {"date", f.date}};
  if (f.has_floor_to_base) {
    j["floor_to_base"] = {{"alpha_rad", f.camera.T_base_floor.yaw_rad},
                          {"dx_m", f.camera.T_base_floor.x},
                          {"dy_m", f.camera.T_base_floor.y}};
  }
  return j;
}

std::string Phase1Text(const Phase1Result& r) {
  std::string out = fmt::format(
      "phase 1 (image -> floor): {} images\n"
      "  segment length error: rms {:.2f} mm, max {:.2f} mm (sides and diagonals)\n"
      "  vertex reprojection:  rms {:.3f} px, max {:.3f} px\n",
      r.view_reprojection_rms_px.size(), r.segment_rms_mm, r.segment_max_mm, r.reprojection_rms_px,
      r.reprojection_max_px);
  for (std::size_t k = 0; k < r.view_reprojection_rms_px.size(); ++k) {
    out +=
        fmt::format("    image {}: reprojection rms {:.3f} px\n", k, r.view_reprojection_rms_px[k]);
  }
  return out;
}

std::string Phase2Text(const Phase2Result& r) {
  std::string out = fmt::format(
      "phase 2 (floor -> robot): alpha {:.3f} deg (+-{:.3f}), dx {:.4f} m (+-{:.1f} mm), dy {:.4f} "
      "m (+-{:.1f} mm)\n"
      "  rotation between views: {:.1f} deg\n"
      "  target point spread across views: rms {:.2f} mm, max {:.2f} mm\n",
      RadToDeg(r.T_base_floor.yaw_rad), r.alpha_sigma_deg, r.T_base_floor.x, r.dx_sigma_mm,
      r.T_base_floor.y, r.dy_sigma_mm, r.rotation_span_deg, r.spread_rms_mm, r.spread_max_mm);
  for (std::size_t j = 0; j < r.point_spread_mm.size() && j < 8; ++j) {
    out += fmt::format("    point {}: spread rms {:.2f} mm\n", j, r.point_spread_mm[j]);
  }
  for (std::size_t i = 0; i < r.view_spread_mm.size(); ++i) {
    const bool dropped = std::find(r.dropped_views.begin(), r.dropped_views.end(),
                                   static_cast<int>(i)) != r.dropped_views.end();
    out += fmt::format("    view {}: {:.2f} mm from the consensus", i, r.view_spread_mm[i]);
    if (i < r.heading_correction_deg.size() && r.heading_correction_deg[i] != 0) {
      out += fmt::format(", odometry heading off by {:+.2f} deg", -r.heading_correction_deg[i]);
    }
    if (i < r.step_length_correction_mm.size() && r.step_length_correction_mm[i] != 0) {
      out += fmt::format(", step length {:+.1f} mm", r.step_length_correction_mm[i]);
    }
    out += dropped ? " (dropped)\n" : "\n";
  }
  return out;
}

namespace {

std::string Trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

std::optional<double> ParseNumber(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

}  // namespace

Expected<std::vector<ViewRow>> ParseViewsCsv(std::string_view text, std::string_view source) {
  std::vector<ViewRow> rows;
  std::istringstream in{std::string(text)};
  std::string line;
  int number = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++number;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ls(trimmed);
    std::string field;
    while (std::getline(ls, field, ',')) fields.push_back(Trim(field));
    if (!trimmed.empty() && trimmed.back() == ',') fields.push_back("");
    const bool header = first && fields.size() >= 2 && !ParseNumber(fields[1]);
    first = false;
    if (header) continue;
    if (fields.size() != 4) {
      return MakeError(ErrorCode::kParse,
                       "{}:{}: expected 4 columns (image, x_m, y_m, yaw_rad), got {}", source,
                       number, fields.size());
    }
    if (fields[0].empty()) {
      return MakeError(ErrorCode::kParse, "{}:{}: empty image path", source, number);
    }
    ViewRow row;
    row.image = fields[0];
    row.line = number;
    const char* names[3] = {"x_m", "y_m", "yaw_rad"};
    double values[3];
    for (int k = 0; k < 3; ++k) {
      auto v = ParseNumber(fields[k + 1]);
      if (!v) {
        return MakeError(ErrorCode::kParse, "{}:{}: {} is not a number ('{}')", source, number,
                         names[k], fields[k + 1]);
      }
      if (!std::isfinite(*v)) {
        return MakeError(ErrorCode::kParse, "{}:{}: {} must be finite, got '{}'", source, number,
                         names[k], fields[k + 1]);
      }
      if (auto ok = CheckedMagnitude(*v, names[k], limits::kMaxCoordinateM); !ok) {
        return MakeError(ErrorCode::kParse, "{}:{}: {}", source, number, ok.error().message);
      }
      values[k] = *v;
    }
    row.T_odom_base = Pose2{values[0], values[1], values[2]};
    rows.push_back(row);
  }
  if (rows.empty()) return MakeError(ErrorCode::kParse, "{}: no views", source);
  return rows;
}

}  // namespace floornav::camera
