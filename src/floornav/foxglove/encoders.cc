#include "floornav/foxglove/encoders.h"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "floornav/core/check.h"
#include "floornav/nav/explorer.h"

namespace floornav::foxglove {
namespace {

using nlohmann::json;

constexpr double kLineHeightM = 0.02;  // drawings sit just above the map's plane

json Time(double time_s) {
  const std::uint64_t ns = ToNanoseconds(time_s);
  return {{"sec", ns / 1'000'000'000ull}, {"nsec", ns % 1'000'000'000ull}};
}
json Vec3(const Eigen::Vector3d& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
json Quat(const Eigen::Quaterniond& q) {
  return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}};
}
json IdentityPose() {
  return {{"position", Vec3(Eigen::Vector3d::Zero())},
          {"orientation", Quat(Eigen::Quaterniond::Identity())}};
}
json Point(Point2 p, double z = kLineHeightM) { return {{"x", p.x}, {"y", p.y}, {"z", z}}; }
json Color(Rgba c) { return {{"r", c.r}, {"g", c.g}, {"b", c.b}, {"a", c.a}}; }

json Entity(std::string_view id, double time_s, std::string_view frame_id) {
  return {{"timestamp", Time(time_s)},
          {"frame_id", frame_id},
          {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}},  // until replaced
          {"frame_locked", false},
          {"metadata", json::array()},
          {"arrows", json::array()},
          {"cubes", json::array()},
          {"spheres", json::array()},
          {"cylinders", json::array()},
          {"lines", json::array()},
          {"triangles", json::array()},
          {"texts", json::array()},
          {"models", json::array()}};
}

json Line(int type, json points, Rgba color, double thickness_m) {
  return {{"type", type},  // 0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST
          {"pose", IdentityPose()},
          {"thickness", thickness_m},
          {"scale_invariant", false},
          {"points", std::move(points)},
          {"color", Color(color)},
          {"colors", json::array()},
          {"indices", json::array()}};
}

// Standard base64 (RFC 4648) of `bytes` appended to `out`. Two characters per table lookup:
// 12 bits index a table of character pairs (an image's base64 is megabytes a second).
void AppendBase64(std::string_view bytes, std::string& out) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  static const std::array<char, 2 * 4096> kPairs = [] {
    std::array<char, 2 * 4096> pairs{};
    for (int v = 0; v < 4096; ++v) {
      pairs[2 * v] = kAlphabet[v >> 6];
      pairs[2 * v + 1] = kAlphabet[v & 63];
    }
    return pairs;
  }();
  const std::size_t whole = bytes.size() / 3;
  const std::size_t start = out.size();
  out.resize(start + whole * 4);  // the whole triplets, written in place
  const auto* in = reinterpret_cast<const std::uint8_t*>(bytes.data());
  char* o = out.data() + start;
  for (std::size_t k = 0; k < whole; ++k, in += 3, o += 4) {
    const std::uint32_t v = (std::uint32_t{in[0]} << 16) | (std::uint32_t{in[1]} << 8) | in[2];
    std::memcpy(o, &kPairs[2 * (v >> 12)], 2);
    std::memcpy(o + 2, &kPairs[2 * (v & 0xFFF)], 2);
  }
  const std::size_t rest = bytes.size() - whole * 3;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{in[0]} << 16;
    if (rest == 2) v |= std::uint32_t{in[1]} << 8;
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
}

// `fields` dumped with the base64 of `bytes` as its "data" (which `fields` holds as ""). The
// base64 needs no JSON escaping: it is spliced into the dump instead of being copied and scanned
// by the JSON library (a PNG frame is ~0.7 MB of it). The pattern cannot occur inside a dumped
// string value, whose quotes are escaped.
std::string DumpWithBase64Data(const json& fields, std::string_view bytes) {
  const std::string rest = fields.dump();
  constexpr std::string_view kEmptyData = "\"data\":\"\"";
  const std::size_t at = rest.find(kEmptyData);
  FLOORNAV_CHECK(at != std::string::npos);
  const std::size_t split = at + kEmptyData.size() - 1;  // before the closing quote
  std::string out;
  out.reserve(rest.size() + (bytes.size() + 2) / 3 * 4);
  out.append(rest, 0, split);
  AppendBase64(bytes, out);
  out.append(rest, split);
  return out;
}

std::string SceneUpdate(json entity) {
  return json{{"deletions", json::array()}, {"entities", json::array({std::move(entity)})}}.dump();
}

}  // namespace

std::uint64_t ToNanoseconds(double time_s) {
  if (!(time_s > 0)) return 0;
  return static_cast<std::uint64_t>(std::llround(time_s * 1e9));
}

Transform3 ToTransform3(const Pose2& pose) {
  Transform3 t;
  t.translation = {pose.x, pose.y, 0.0};
  t.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(pose.yaw_rad, Eigen::Vector3d::UnitZ()));
  return t;
}

Expected<Transform3> CameraInBase(const camera::FloorCamera& camera, const Eigen::Matrix3d& K) {
  if (!K.allFinite() || std::abs(K.determinant()) < 1e-12 || !camera.H_image_floor.allFinite()) {
    return MakeError(ErrorCode::kInvalidArgument, "camera matrix or homography not usable");
  }
  // H ~ K [r1 r2 t]: scale so that r1 is a unit vector (positive: floor points in front).
  const Eigen::Matrix3d M = K.inverse() * camera.H_image_floor;
  const double norm = M.col(0).norm();
  if (!(norm > 1e-12)) return MakeError(ErrorCode::kInvalidArgument, "degenerate homography");
  const Eigen::Matrix3d A = M / norm;
  Eigen::Matrix3d R;
  R.col(0) = A.col(0);
  R.col(1) = A.col(1);
  R.col(2) = A.col(0).cross(A.col(1));
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d R_camera_floor = svd.matrixU() * svd.matrixV().transpose();
  const Eigen::Matrix3d R_floor_camera = R_camera_floor.transpose();
  const Eigen::Vector3d c_floor = -R_floor_camera * A.col(2);
  // T_base_floor is planar: a yaw and a shift.
  const Transform3 base_floor = ToTransform3(camera.T_base_floor);
  Transform3 out;
  out.rotation = base_floor.rotation * Eigen::Quaterniond(R_floor_camera);
  out.rotation.normalize();
  out.translation = base_floor.rotation * c_floor + base_floor.translation;
  return out;
}

std::string EncodeGrid(const mapping::OccupancyGrid& grid, double time_s,
                       std::string_view frame_id) {
  std::string data(grid.cells().size(), '\0');
  for (std::size_t i = 0; i < data.size(); ++i) {
    switch (grid.cells()[i]) {
      case mapping::CellState::kFree:
        data[i] = 0;
        break;
      case mapping::CellState::kUnknown:
        data[i] = 50;
        break;
      case mapping::CellState::kOccupied:
        data[i] = 100;
        break;
    }
  }
  const auto& g = grid.geometry();
  const json fields{{"timestamp", Time(time_s)},
                    {"frame_id", frame_id},
                    {"pose",
                     {{"position", Vec3({g.origin.x, g.origin.y, 0.0})},
                      {"orientation", Quat(Eigen::Quaterniond::Identity())}}},
                    {"column_count", g.width},
                    {"cell_size", {{"x", g.resolution_m}, {"y", g.resolution_m}}},
                    {"row_stride", g.width},
                    {"cell_stride", 1},
                    {"fields", json::array({{{"name", "occupancy"}, {"offset", 0}, {"type", 1}}})},
                    {"data", ""}};
  return DumpWithBase64Data(fields, data);
}

std::string EncodeFrameTransform(std::string_view parent, std::string_view child,
                                 const Transform3& T_parent_child, double time_s) {
  return json{{"timestamp", Time(time_s)},
              {"parent_frame_id", parent},
              {"child_frame_id", child},
              {"translation", Vec3(T_parent_child.translation)},
              {"rotation", Quat(T_parent_child.rotation)}}
      .dump();
}

Expected<std::string> EncodeJpeg(const cv::Mat& image, int quality) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    return MakeError(ErrorCode::kInvalidArgument, "JPEG needs an 8-bit, 1- or 3-channel image");
  }
  if (quality < 1 || quality > 100) {
    return MakeError(ErrorCode::kInvalidArgument, "JPEG quality {} not in [1, 100]", quality);
  }
  std::vector<uchar> bytes;
  if (!cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    return MakeError(ErrorCode::kInternal, "JPEG encoding failed");
  }
  return std::string(bytes.begin(), bytes.end());
}

std::string EncodeCompressedImage(std::string_view bytes, std::string_view frame_id, double time_s,
                                  std::string_view format) {
  return DumpWithBase64Data(
      json{{"timestamp", Time(time_s)}, {"frame_id", frame_id}, {"data", ""}, {"format", format}},
      bytes);
}

Expected<std::string> EncodeMaskPng(const cv::Mat& mask) {
  if (mask.empty() || mask.type() != CV_8UC1) {
    return MakeError(ErrorCode::kInvalidArgument, "a mask PNG needs an 8-bit, 1-channel image");
  }
  cv::Mat binary;
  cv::compare(mask, 0, binary, cv::CMP_GT);  // any non-zero value is floor: 255
  std::vector<uchar> bytes;
  // One bit per pixel, run-length deflate: a mask's long runs make this small and fast.
  if (!cv::imencode(
          ".png", binary, bytes,
          {cv::IMWRITE_PNG_BILEVEL, 1, cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_RLE})) {
    return MakeError(ErrorCode::kInternal, "mask PNG encoding failed");
  }
  return std::string(bytes.begin(), bytes.end());
}

std::string EncodeCameraCalibration(int width_px, int height_px, const Eigen::Matrix3d& K,
                                    const std::vector<double>& distortion,
                                    std::string_view frame_id, double time_s) {
  json k = json::array(), p = json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k.push_back(K(r, c));
    for (int c = 0; c < 4; ++c) p.push_back(c < 3 ? K(r, c) : 0.0);
  }
  std::vector<double> d = distortion;
  d.resize(std::max<std::size_t>(d.size(), 5), 0.0);
  return json{{"timestamp", Time(time_s)},
              {"frame_id", frame_id},
              {"width", width_px},
              {"height", height_px},
              {"distortion_model", "plumb_bob"},
              {"D", d},
              {"K", k},
              {"R", {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}},
              {"P", p}}
      .dump();
}

std::string EncodeSonar(const robot::SonarScan& scan,
                        const std::vector<robot::SonarTransducer>& layout, double time_s,
                        int bins) {
  bins = std::max(bins, 1);
  std::vector<double> ranges(static_cast<std::size_t>(bins), 0.0);
  const double step = 2 * M_PI / bins;
  for (std::size_t i = 0; i < layout.size() && i < scan.ranges_m.size(); ++i) {
    const double r = scan.ranges_m[i];
    if (!std::isfinite(r) || r >= scan.max_range_m) continue;  // no echo: nothing to draw
    const Point2 hit = layout[i].T_base_sonar * Point2{r, 0.0};
    const double bearing = std::atan2(hit.y, hit.x);
    const int bin = std::clamp(static_cast<int>(std::floor((bearing + M_PI) / step)), 0, bins - 1);
    const double distance = std::hypot(hit.x, hit.y);
    double& slot = ranges[static_cast<std::size_t>(bin)];
    if (slot == 0.0 || distance < slot) slot = distance;
  }
  return json{{"timestamp", Time(time_s)},    {"frame_id", "base_link"},
              {"pose", IdentityPose()},       {"start_angle", -M_PI + step / 2},
              {"end_angle", M_PI - step / 2}, {"ranges", ranges},
              {"intensities", json::array()}}
      .dump();
}

std::string EncodePolyline(std::string_view id, const std::vector<Point2>& points, Rgba color,
                           double thickness_m, double time_s, std::string_view frame_id) {
  json entity = Entity(id, time_s, frame_id);
  if (points.size() >= 2) {
    json pts = json::array();
    for (const Point2& p : points) pts.push_back(Point(p));
    entity["lines"].push_back(Line(0, std::move(pts), color, thickness_m));
  }
  return SceneUpdate(std::move(entity));
}

std::string EncodeGrownObstacles(const planning::CSpaceGrid& cspace, double time_s) {
  json entity = Entity("grown_obstacles", time_s, "map");
  const auto& g = cspace.geometry;
  const Rgba color{0.9, 0.35, 0.1, 0.35};
  if (!cspace.blocked.empty()) {
    for (int y = 0; y < cspace.blocked.rows; ++y) {
      const auto* row = cspace.blocked.ptr<std::uint8_t>(y);
      for (int x = 0; x < cspace.blocked.cols;) {
        if (row[x] == 0) {
          ++x;
          continue;
        }
        int end = x;
        while (end < cspace.blocked.cols && row[end] != 0) ++end;
        const double cx = g.origin.x + (x + end) * 0.5 * g.resolution_m;
        const double cy = g.origin.y + (y + 0.5) * g.resolution_m;
        entity["cubes"].push_back(
            {{"pose",
              {{"position", Vec3({cx, cy, 0.005})},
               {"orientation", Quat(Eigen::Quaterniond::Identity())}}},
             {"size", Vec3({(end - x) * g.resolution_m, g.resolution_m, 0.01})},
             {"color", Color(color)}});
        x = end;
      }
    }
  }
  return SceneUpdate(std::move(entity));
}

std::string EncodeVisibilityGraph(const std::vector<std::pair<Point2, Point2>>& links,
                                  double time_s) {
  json entity = Entity("visibility_graph", time_s, "map");
  if (!links.empty()) {
    json pts = json::array();
    for (const auto& [a, b] : links) {
      pts.push_back(Point(a));
      pts.push_back(Point(b));
    }
    entity["lines"].push_back(Line(2, std::move(pts), {0.3, 0.5, 1.0, 0.5}, 0.01));
  }
  return SceneUpdate(std::move(entity));
}

std::string EncodeExploration(const nav::ExplorePicture* picture, double time_s) {
  json entity = Entity("exploration", time_s, "map");
  if (!picture) return SceneUpdate(std::move(entity));
  const auto flat = [](Point2 p, double side, Rgba color) {
    return json{{"pose",
                 {{"position", Vec3({p.x, p.y, 0.01})},
                  {"orientation", Quat(Eigen::Quaterniond::Identity())}}},
                {"size", Vec3({side, side, 0.01})},
                {"color", Color(color)}};
  };
  const Rgba open{0.0, 0.78, 0.9, 1.0}, given_up{0.59, 0.27, 0.78, 0.45};
  const Rgba view_color{0.83, 0.33, 0.0, 1.0};
  for (const nav::PictureFrontier& f : picture->frontiers) {
    const Rgba color = f.fate == nav::FrontierFate::kOpen ? open : given_up;
    for (Point2 c : f.cells) entity["cubes"].push_back(flat(c, picture->cell_m, color));
  }
  for (Point2 u : picture->unreachable)
    entity["cubes"].push_back(flat(u, 0.1, {0.59, 0.27, 0.78, 0.8}));
  if (const auto& v = picture->view) {
    entity["spheres"].push_back({{"pose",
                                  {{"position", Vec3({v->pose.x, v->pose.y, 0.1})},
                                   {"orientation", Quat(Eigen::Quaterniond::Identity())}}},
                                 {"size", Vec3({0.2, 0.2, 0.2})},
                                 {"color", Color(view_color)}});
    const Point2 ahead = v->pose * Point2{0.6, 0.0};
    entity["lines"].push_back(
        Line(2, json::array({Point(v->pose.translation()), Point(ahead)}), view_color, 0.04));
    if (picture->view_outline.size() >= 3) {
      json outline = json::array();
      for (Point2 p : picture->view_outline) outline.push_back(Point(p));
      entity["lines"].push_back(Line(1, std::move(outline), view_color, 0.02));
    }
  }
  return SceneUpdate(std::move(entity));
}

std::string EncodeLog(LogLevel level, std::string_view message, std::string_view name,
                      double time_s) {
  return json{{"timestamp", Time(time_s)},
              {"level", static_cast<int>(level)},
              {"message", message},
              {"name", name},
              {"file", ""},
              {"line", 0}}
      .dump();
}

Expected<Pose2> DecodeGoal(std::string_view pose_in_frame_json) {
  const json j = json::parse(pose_in_frame_json, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    return MakeError(ErrorCode::kParse, "goal: not a JSON object");
  }
  // Not j.value("frame_id", ""): it throws when frame_id is there but not a string.
  const auto frame_it = j.find("frame_id");
  if (frame_it != j.end() && !frame_it->is_string()) {
    return MakeError(ErrorCode::kParse, "goal: frame_id is not a string");
  }
  const std::string frame = frame_it != j.end() ? frame_it->get<std::string>() : std::string();
  if (!frame.empty() && frame != "map") {
    return MakeError(ErrorCode::kParse, "goal: frame '{}' (only 'map')", frame);
  }
  const auto pose = j.find("pose");
  if (pose == j.end() || !pose->is_object() || !pose->contains("position") ||
      !(*pose)["position"].is_object()) {
    return MakeError(ErrorCode::kParse, "goal: no pose.position");
  }
  auto number = [](const json& o, const char* key, double fallback) {
    const auto it = o.find(key);
    return it != o.end() && it->is_number() ? it->get<double>() : fallback;
  };
  const json& p = (*pose)["position"];
  const double nan = std::nan("");
  Pose2 goal{number(p, "x", nan), number(p, "y", nan), 0.0};
  if (const auto q = pose->find("orientation"); q != pose->end() && q->is_object()) {
    const double x = number(*q, "x", 0), y = number(*q, "y", 0), z = number(*q, "z", 0),
                 w = number(*q, "w", 1);
    goal.yaw_rad = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  }
  if (!IsFinite(goal)) return MakeError(ErrorCode::kInvalidArgument, "goal: position not finite");
  return goal;
}

std::string Base64(std::string_view bytes) {
  std::string out;
  AppendBase64(bytes, out);
  return out;
}

}  // namespace floornav::foxglove
