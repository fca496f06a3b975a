#include "floornav/sim/sim_cli.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "floornav/sim/renderer.h"

namespace floornav::sim {
namespace {

Expected<std::vector<double>> ParseNumbers(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(v)) {
      return MakeError(ErrorCode::kUsage, "{} '{}': '{}' is not a finite number", what, text, item);
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace

Expected<Pose2> ParsePose(const std::string& text) {
  auto v = ParseNumbers(text, "pose");
  if (!v) return tl::unexpected(v.error());
  if (v->size() != 3) return MakeError(ErrorCode::kUsage, "pose '{}': expected x,y,yaw", text);
  return Pose2{(*v)[0], (*v)[1], (*v)[2]};
}

Expected<std::vector<Point2>> ParsePath(const std::string& text) {
  std::vector<Point2> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ';')) {
    if (item.empty()) continue;
    auto v = ParseNumbers(item, "path point");
    if (!v) return tl::unexpected(v.error());
    if (v->size() != 2)
      return MakeError(ErrorCode::kUsage, "path '{}': point '{}' is not x,y", text, item);
    out.push_back({(*v)[0], (*v)[1]});
  }
  if (out.empty()) return MakeError(ErrorCode::kUsage, "path '{}': no points (x1,y1;x2,y2)", text);
  return out;
}

cv::Mat LabelsForDisplay(const cv::Mat& labels) {
  cv::Mat out;
  labels.convertTo(out, CV_8U, 100.0);
  return out;
}

cv::Mat LabelsFromDisplay(const cv::Mat& image) {
  cv::Mat out(image.size(), CV_8UC1);
  for (int y = 0; y < image.rows; ++y) {
    const std::uint8_t* in = image.ptr<std::uint8_t>(y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      const int v = in[x];
      o[x] = v <= 2 ? static_cast<std::uint8_t>(v)
                    : static_cast<std::uint8_t>(std::clamp((v + 50) / 100, 0, 2));
    }
  }
  return out;
}

}  // namespace floornav::sim
