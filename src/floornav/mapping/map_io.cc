#include "floornav/mapping/map_io.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "floornav/core/config.h"
#include "floornav/core/file_util.h"
#include "floornav/core/log.h"

namespace floornav::mapping {
namespace fs = std::filesystem;

namespace {

template <class T>
Expected<T> Required(const YAML::Node& root, const char* key, const std::string& path) {
  const YAML::Node node = root[key];
  if (!node.IsDefined()) return MakeError(ErrorCode::kParse, "{}: missing key '{}'", path, key);
  try {
    T value = node.as<T>();
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) {
        return MakeError(ErrorCode::kParse, "{}:{}: '{}' must be finite", path,
                         node.Mark().line + 1, key);
      }
    }
    return value;
  } catch (const YAML::Exception&) {
    return MakeError(ErrorCode::kParse, "{}:{}: '{}' has the wrong type", path,
                     node.Mark().line + 1, key);
  }
}

Expected<RosMapMetadata> ParseMetadata(const std::string& yaml_path) {
  auto root = config::LoadYamlFile(yaml_path);
  if (!root) return tl::unexpected(root.error());
  if (!root->IsMap()) return MakeError(ErrorCode::kParse, "{}: not a map_server YAML", yaml_path);
  for (const auto& entry : *root) {
    const std::string key = entry.first.Scalar();
    static const char* kKnown[] = {"image",           "resolution",  "origin", "negate",
                                   "occupied_thresh", "free_thresh", "mode"};
    if (std::find(std::begin(kKnown), std::end(kKnown), key) == std::end(kKnown)) {
      spdlog::warn("{}: ignoring key '{}' (not a map_server key)", yaml_path, key);
    }
  }
  RosMapMetadata m;
  auto image = Required<std::string>(*root, "image", yaml_path);
  if (!image) return tl::unexpected(image.error());
  m.image = *image;
  auto resolution = Required<double>(*root, "resolution", yaml_path);
  if (!resolution) return tl::unexpected(resolution.error());
  if (*resolution <= 0) {
    return MakeError(ErrorCode::kParse, "{}: resolution must be positive, got {}", yaml_path,
                     *resolution);
  }
  m.resolution_m = *resolution;
  auto origin = Required<std::vector<double>>(*root, "origin", yaml_path);
  if (!origin) return tl::unexpected(origin.error());
  if (origin->size() != 3 || !std::isfinite((*origin)[0]) || !std::isfinite((*origin)[1]) ||
      !std::isfinite((*origin)[2])) {
    return MakeError(ErrorCode::kParse, "{}: origin must be three finite numbers [x, y, yaw]",
                     yaml_path);
  }
  m.origin = {(*origin)[0], (*origin)[1], (*origin)[2]};
  if (std::abs(m.origin.yaw_rad) > 1e-9) {
    return MakeError(ErrorCode::kUnsupported,
                     "{}: origin yaw {} rad is not supported (rotate the image instead)", yaml_path,
                     m.origin.yaw_rad);
  }
  if ((*root)["negate"]) {
    auto negate = Required<int>(*root, "negate", yaml_path);
    if (!negate) return tl::unexpected(negate.error());
    m.negate = *negate != 0;
  }
  if ((*root)["occupied_thresh"]) {
    auto t = Required<double>(*root, "occupied_thresh", yaml_path);
    if (!t) return tl::unexpected(t.error());
    m.occupied_thresh = *t;
  }
  if ((*root)["free_thresh"]) {
    auto t = Required<double>(*root, "free_thresh", yaml_path);
    if (!t) return tl::unexpected(t.error());
    m.free_thresh = *t;
  }
  if ((*root)["mode"]) {
    auto mode = Required<std::string>(*root, "mode", yaml_path);
    if (!mode) return tl::unexpected(mode.error());
    m.mode = *mode;
  }
  if (m.mode != "trinary" && m.mode != "scale" && m.mode != "raw") {
    return MakeError(ErrorCode::kParse, "{}: unknown mode '{}' (trinary, scale or raw)", yaml_path,
                     m.mode);
  }
  if (!(m.free_thresh >= 0 && m.free_thresh <= m.occupied_thresh && m.occupied_thresh <= 1)) {
    return MakeError(ErrorCode::kParse,
                     "{}: thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1",
                     yaml_path);
  }
  return m;
}

CellState Classify(int value, const RosMapMetadata& m) {
  if (m.mode == "raw") {
    if (value == 255 || value > 100) return CellState::kUnknown;
    const double p = value / 100.0;
    if (p > m.occupied_thresh) return CellState::kOccupied;
    if (p < m.free_thresh) return CellState::kFree;
    return CellState::kUnknown;
  }
  const double p = m.negate ? value / 255.0 : (255.0 - value) / 255.0;
  if (p > m.occupied_thresh) return CellState::kOccupied;
  if (p < m.free_thresh) return CellState::kFree;
  return CellState::kUnknown;
}

}  // namespace

Expected<OccupancyGrid> LoadRosMap(const std::string& yaml_path) {
  return LoadRosMap(yaml_path, nullptr);
}

Expected<OccupancyGrid> LoadRosMap(const std::string& yaml_path, RosMapMetadata* metadata) {
  auto meta = ParseMetadata(yaml_path);
  if (!meta) return tl::unexpected(meta.error());
  fs::path image_path = meta->image;
  if (image_path.is_relative()) image_path = fs::path(yaml_path).parent_path() / image_path;
  std::error_code ec;
  if (!fs::is_regular_file(image_path, ec)) {
    return MakeError(ErrorCode::kNotFound, "{}: map image {} not found", yaml_path,
                     image_path.string());
  }
  cv::Mat image = cv::imread(image_path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    return MakeError(ErrorCode::kParse, "{}: map image {} is not a readable image", yaml_path,
                     image_path.string());
  }
  if (image.depth() == CV_16U) image.convertTo(image, CV_8U, 1.0 / 257.0);
  if (image.depth() != CV_8U) {
    return MakeError(ErrorCode::kUnsupported, "{}: unsupported map image depth", yaml_path);
  }
  if (image.channels() == 4) {
    cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  }
  if (image.channels() == 3) {
    // map_server averages the colour channels.
    cv::Mat gray(image.rows, image.cols, CV_8UC1);
    for (int r = 0; r < image.rows; ++r) {
      for (int c = 0; c < image.cols; ++c) {
        const cv::Vec3b px = image.at<cv::Vec3b>(r, c);
        gray.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>((px[0] + px[1] + px[2]) / 3);
      }
    }
    image = gray;
  }
  GridGeometry geometry{
      image.cols, image.rows, meta->resolution_m, {meta->origin.x, meta->origin.y}};
  OccupancyGrid grid(geometry);
  auto& cells = grid.mutable_cells();
  for (int row = 0; row < image.rows; ++row) {
    const std::uint8_t* src = image.ptr<std::uint8_t>(row);
    const int y = image.rows - 1 - row;  // first image row is the top of the map
    for (int x = 0; x < image.cols; ++x) {
      cells[static_cast<std::size_t>(y) * image.cols + x] = Classify(src[x], *meta);
    }
  }
  if (metadata) *metadata = *meta;
  return grid;
}

Expected<void> SaveRosMap(const OccupancyGrid& grid, const std::string& yaml_path) {
  if (auto ok = Validate(grid.geometry()); !ok) return ok;
  const fs::path yaml(yaml_path);
  const std::string image_name = yaml.stem().string() + ".pgm";
  const fs::path image_path = yaml.parent_path() / image_name;
  cv::Mat image(grid.height(), grid.width(), CV_8UC1);
  for (int y = 0; y < grid.height(); ++y) {
    std::uint8_t* dst = image.ptr<std::uint8_t>(grid.height() - 1 - y);
    for (int x = 0; x < grid.width(); ++x) {
      switch (grid.at(x, y)) {
        case CellState::kOccupied:
          dst[x] = 0;
          break;
        case CellState::kFree:
          dst[x] = 254;
          break;
        case CellState::kUnknown:
          dst[x] = 205;
          break;
      }
    }
  }
  auto written = WriteViaTempFile(image_path.string(), [&](const std::string& temp) {
    return cv::imwrite(temp, image, {cv::IMWRITE_PXM_BINARY, 1});
  });
  if (!written) return written;
  const auto& o = grid.geometry().origin;
  const std::string text = fmt::format(
      "image: {}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\n"
      "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
      image_name, grid.resolution_m(), o.x, o.y);
  return WriteFileAtomic(yaml_path, text);
}

}  // namespace floornav::mapping
