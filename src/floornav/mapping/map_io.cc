#include "floornav/mapping/map_io.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string_view>

#include "floornav/core/check.h"
#include "floornav/core/checked.h"
#include "floornav/core/config.h"
#include "floornav/core/file_util.h"
#include "floornav/core/image_io.h"
#include "floornav/core/limits.h"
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

}  // namespace

Expected<RosMapMetadata> ParseRosMapYaml(const std::string& text, const std::string& yaml_path) {
  auto root = config::ParseYaml(text, yaml_path);
  if (!root) return tl::unexpected(root.error());
  if (!root->IsMap()) return MakeError(ErrorCode::kParse, "{}: not a map_server YAML", yaml_path);
  for (const auto& entry : *root) {
    const std::string key = entry.first.Scalar();
    static const char* kKnown[] = {"image",           "resolution",    "origin", "negate",
                                   "occupied_thresh", "free_thresh",   "mode",   "image_width",
                                   "image_height",    "image_checksum"};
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
  if (!(*resolution >= limits::kMinResolutionM && *resolution <= limits::kMaxResolutionM)) {
    return MakeError(ErrorCode::kParse, "{}: resolution {} m is outside the limit of {}..{} m",
                     yaml_path, *resolution, limits::kMinResolutionM, limits::kMaxResolutionM);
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
  for (int i = 0; i < 2; ++i) {
    if (auto ok = CheckedMagnitude((*origin)[i], i == 0 ? "origin x" : "origin y",
                                   limits::kMaxCoordinateM);
        !ok) {
      return MakeError(ErrorCode::kParse, "{}: {} m", yaml_path, ok.error().message);
    }
  }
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
  for (auto [key, out] : {std::pair<const char*, long long*>{"image_width", &m.image_width},
                          {"image_height", &m.image_height}}) {
    if (!(*root)[key]) continue;
    auto v = Required<long long>(*root, key, yaml_path);
    if (!v) return tl::unexpected(v.error());
    *out = *v;
  }
  if ((*root)["image_checksum"]) {
    auto sum = Required<std::string>(*root, "image_checksum", yaml_path);
    if (!sum) return tl::unexpected(sum.error());
    m.image_checksum = *sum;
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

namespace {

// One read of the whole file into an uninitialised buffer (ReadFile goes through stream
// iterators and zero-fills: slow for big maps).
struct FileBytes {
  std::unique_ptr<char[]> data;
  std::size_t size = 0;
  std::string_view view() const { return {data.get(), size}; }
};

Expected<FileBytes> ReadWholeFile(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return MakeError(ErrorCode::kIo, "{}: cannot open", path);
  FileBytes out;
  bool failed = std::fseek(f, 0, SEEK_END) != 0;
  const long size = failed ? -1 : std::ftell(f);
  failed = failed || size < 0;
  if (!failed) {
    std::rewind(f);
    out.data.reset(new char[static_cast<std::size_t>(size) + 1]);
    out.size = std::fread(out.data.get(), 1, static_cast<std::size_t>(size), f);
    failed = out.size != static_cast<std::size_t>(size) || std::ferror(f) != 0;
  }
  std::fclose(f);
  if (failed) return MakeError(ErrorCode::kIo, "{}: read failed", path);
  return out;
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

Expected<cv::Mat> DecodePgmView(std::string_view bytes, const std::string& source);

Expected<OccupancyGrid> LoadRosMap(const std::string& yaml_path) {
  return LoadRosMap(yaml_path, nullptr);
}

Expected<OccupancyGrid> LoadRosMap(const std::string& yaml_path, RosMapMetadata* metadata) {
  auto text = ReadFile(yaml_path);
  if (!text) return tl::unexpected(text.error());
  auto meta = ParseRosMapYaml(*text, yaml_path);
  if (!meta) return tl::unexpected(meta.error());
  fs::path image_path = meta->image;
  if (image_path.is_relative()) image_path = fs::path(yaml_path).parent_path() / image_path;
  std::error_code ec;
  if (!fs::is_regular_file(image_path, ec)) {
    return MakeError(ErrorCode::kNotFound, "{}: map image {} not found", yaml_path,
                     image_path.string());
  }
  auto bytes = ReadWholeFile(image_path.string());
  if (!bytes) return tl::unexpected(bytes.error());
  auto grid = DecodeRosMapImage(*meta, bytes->view(), image_path.string(), yaml_path);
  if (grid && metadata) *metadata = *meta;
  return grid;
}

std::string MapImageChecksum(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64
  for (const char c : bytes) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 1099511628211ull;
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

namespace {

// Decodes a PNG, JPEG or BMP map image (anything but PGM) to 8-bit grey plus its alpha.
Expected<cv::Mat> DecodeOtherImage(std::string_view data, const std::string& image_source,
                                   const std::string& yaml_path, cv::Mat& alpha) {
  auto decoded = DecodeImage(data, image_source, cv::IMREAD_UNCHANGED, limits::kMaxMapSideCells,
                             limits::kMaxMapCells);
  if (!decoded) return tl::unexpected(Annotate(decoded.error(), yaml_path));
  cv::Mat image = *decoded;
  if (image.depth() == CV_16U) image.convertTo(image, CV_8U, 1.0 / 257.0);
  if (image.depth() != CV_8U) {
    return MakeError(ErrorCode::kUnsupported, "{}: unsupported map image depth", yaml_path);
  }
  if (image.channels() == 4) {
    cv::extractChannel(image, alpha, 3);
    cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  } else if (image.channels() == 2) {
    cv::extractChannel(image, alpha, 1);
    cv::extractChannel(image, image, 0);
  }
  if (image.channels() == 3) {
    // map_server averages the colour channels.
    cv::Mat gray(image.rows, image.cols, CV_8UC1);
    for (int r = 0; r < image.rows; ++r) {
      const cv::Vec3b* src = image.ptr<cv::Vec3b>(r);
      std::uint8_t* dst = gray.ptr<std::uint8_t>(r);
      for (int c = 0; c < image.cols; ++c) {
        dst[c] = static_cast<std::uint8_t>((src[c][0] + src[c][1] + src[c][2]) / 3);
      }
    }
    image = gray;
  }
  return image;
}

// The YAML's optional pair keys (written by SaveRosMap) must describe this image.
Expected<void> CheckPair(const RosMapMetadata& meta, std::string_view data, const cv::Mat& image,
                         const std::string& image_source, const std::string& yaml_path) {
  if ((meta.image_width >= 0 && meta.image_width != image.cols) ||
      (meta.image_height >= 0 && meta.image_height != image.rows)) {
    return MakeError(ErrorCode::kParse,
                     "{}: image_width x image_height = {} x {} but map image {} is {} x {} "
                     "(the map and its image are not one pair)",
                     yaml_path, meta.image_width, meta.image_height, image_source, image.cols,
                     image.rows);
  }
  if (!meta.image_checksum.empty() && meta.image_checksum != MapImageChecksum(data)) {
    return MakeError(ErrorCode::kParse,
                     "{}: image_checksum {} does not match map image {} ({}): the map and its "
                     "image are not one pair (remove the key to accept an edited image)",
                     yaml_path, meta.image_checksum, image_source, MapImageChecksum(data));
  }
  return {};
}

}  // namespace

Expected<OccupancyGrid> DecodeRosMapImage(const RosMapMetadata& meta, std::string_view data,
                                          const std::string& image_source,
                                          const std::string& yaml_path) {
  cv::Mat image;
  cv::Mat alpha;  // scale mode: fully transparent pixels are unknown (as map_server does)
  const std::string ext = fs::path(image_source).extension().string();
  const bool pnm_magic = data.size() >= 2 && data[0] == 'P' && (data[1] == '2' || data[1] == '5');
  if (pnm_magic) {
    auto pgm = DecodePgmView(data, image_source);
    if (!pgm) return tl::unexpected(Annotate(pgm.error(), yaml_path));
    image = *pgm;
  } else if (ext == ".pgm") {
    return MakeError(ErrorCode::kParse,
                     "{}: map image {} is not a PGM (wrong magic number, expected P5 or P2)",
                     yaml_path, image_source);
  } else {
    auto other = DecodeOtherImage(data, image_source, yaml_path, alpha);
    if (!other) return tl::unexpected(other.error());
    image = *other;
  }
  if (image.cols <= 0 || image.rows <= 0) {
    return MakeError(ErrorCode::kParse, "{}: map image {} is empty", yaml_path, image_source);
  }
  if (auto ok = CheckPair(meta, data, image, image_source, yaml_path); !ok) {
    return tl::unexpected(ok.error());
  }
  const double width_m = image.cols * meta.resolution_m;
  const double height_m = image.rows * meta.resolution_m;
  if (width_m > limits::kMaxMapExtentM || height_m > limits::kMaxMapExtentM) {
    return MakeError(ErrorCode::kParse,
                     "{}: map extent {} x {} m ({} x {} cells of {} m) exceeds the limit of {} m",
                     yaml_path, width_m, height_m, image.cols, image.rows, meta.resolution_m,
                     limits::kMaxMapExtentM);
  }
  GridGeometry geometry{image.cols, image.rows, meta.resolution_m, {meta.origin.x, meta.origin.y}};
  OccupancyGrid grid(geometry);
  // One classification per grey level.
  CellState table[256];
  for (int v = 0; v < 256; ++v) table[v] = Classify(v, meta);
  const bool use_alpha = !alpha.empty() && meta.mode == "scale";
  auto& cells = grid.mutable_cells();
  for (int row = 0; row < image.rows; ++row) {
    const std::uint8_t* src = image.ptr<std::uint8_t>(row);
    const std::uint8_t* a = use_alpha ? alpha.ptr<std::uint8_t>(row) : nullptr;
    CellState* dst = &cells[static_cast<std::size_t>(image.rows - 1 - row) * image.cols];
    for (int x = 0; x < image.cols; ++x) dst[x] = table[src[x]];
    if (a) {
      for (int x = 0; x < image.cols; ++x) {
        if (a[x] == 0) dst[x] = CellState::kUnknown;
      }
    }
  }
  return grid;
}

Expected<cv::Mat> DecodePgm(const std::string& bytes, const std::string& source) {
  auto view = DecodePgmView(bytes, source);
  if (!view) return view;
  return view->clone();  // own the pixels (the view may point into `bytes`)
}

// As DecodePgm, but an 8-bit binary raster is returned as a view into `bytes` (no copy).
Expected<cv::Mat> DecodePgmView(std::string_view bytes, const std::string& source) {
  std::size_t pos = 0;
  if (bytes.size() < 2 || bytes[0] != 'P' || (bytes[1] != '5' && bytes[1] != '2')) {
    return MakeError(ErrorCode::kParse, "{}: not a PGM (wrong magic number, expected P5 or P2)",
                     source);
  }
  const bool ascii = bytes[1] == '2';
  pos = 2;
  auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  auto skip_space_and_comments = [&] {
    while (pos < bytes.size()) {
      if (is_space(bytes[pos])) {
        ++pos;
      } else if (bytes[pos] == '#') {
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
      } else {
        break;
      }
    }
  };
  auto read_int = [&](const char* what) -> Expected<long> {
    skip_space_and_comments();
    long value = 0;
    int digits = 0;
    while (pos < bytes.size() && bytes[pos] >= '0' && bytes[pos] <= '9' && digits < 10) {
      value = value * 10 + (bytes[pos] - '0');
      ++pos;
      ++digits;
    }
    if (digits == 0 || digits >= 10) {
      return MakeError(ErrorCode::kParse, "{}: PGM header: bad {}", source, what);
    }
    return value;
  };
  auto width = read_int("width");
  if (!width) return tl::unexpected(width.error());
  auto height = read_int("height");
  if (!height) return tl::unexpected(height.error());
  auto maxval = read_int("maximum value");
  if (!maxval) return tl::unexpected(maxval.error());
  // Checked before anything is allocated (an ASCII header may claim any size).
  if (auto size =
          CheckedRasterSize(*width, *height, "PGM", limits::kMaxMapSideCells, limits::kMaxMapCells);
      !size) {
    return MakeError(ErrorCode::kParse, "{}: {}", source, size.error().message);
  }
  if (*maxval <= 0 || *maxval > 65535) {
    return MakeError(ErrorCode::kParse, "{}: PGM maximum value {} is out of range", source,
                     *maxval);
  }
  const int w = static_cast<int>(*width), h = static_cast<int>(*height);
  const std::size_t n = static_cast<std::size_t>(w) * h;
  // Allocated only where the raster is converted (8-bit binary is a view into `bytes`).
  cv::Mat image;
  std::uint8_t* out = nullptr;
  auto allocate = [&] {
    image.create(h, w, CV_8UC1);
    out = image.ptr<std::uint8_t>(0);
  };
  const long mv = *maxval;
  auto scale8 = [mv](long v) {
    return static_cast<std::uint8_t>(mv == 255 ? v : (v * 255 + mv / 2) / mv);
  };
  if (ascii) {
    // Each value takes a digit and a separator: a header claiming more than the file can
    // hold is refused before the raster is allocated.
    if ((bytes.size() - pos + 1) / 2 < n) {
      return MakeError(ErrorCode::kParse,
                       "{}: PGM header says {}x{} ({} values) but the file holds {} bytes", source,
                       w, h, n, bytes.size() - pos);
    }
    allocate();
    for (std::size_t i = 0; i < n; ++i) {
      auto v = read_int("pixel value");
      if (!v) {
        return MakeError(ErrorCode::kParse,
                         "{}: PGM header says {}x{} ({} values) but the data ends after {}", source,
                         w, h, n, i);
      }
      if (*v > mv) {
        return MakeError(ErrorCode::kParse, "{}: PGM value {} exceeds the maximum {}", source, *v,
                         mv);
      }
      out[i] = scale8(*v);
    }
    skip_space_and_comments();
    if (pos != bytes.size()) {
      return MakeError(ErrorCode::kParse,
                       "{}: PGM header says {}x{} but the file holds more values", source, w, h);
    }
    return image;
  }
  // Binary: exactly one whitespace byte after the maximum value, then the raster.
  if (pos >= bytes.size() || !is_space(bytes[pos])) {
    return MakeError(ErrorCode::kParse, "{}: PGM header is not followed by pixel data", source);
  }
  ++pos;
  const std::size_t bpp = mv < 256 ? 1 : 2;
  const std::size_t need = n * bpp;
  const std::size_t have = bytes.size() - pos;
  if (have < need) {
    return MakeError(ErrorCode::kParse,
                     "{}: PGM header says {}x{} ({} bytes of pixels) but the file holds {}", source,
                     w, h, need, have);
  }
  for (std::size_t i = pos + need; i < bytes.size(); ++i) {
    if (!is_space(bytes[i])) {
      return MakeError(ErrorCode::kParse,
                       "{}: PGM header says {}x{} ({} bytes of pixels) but the file holds {}",
                       source, w, h, need, have);
    }
  }
  const auto* src = reinterpret_cast<const std::uint8_t*>(bytes.data() + pos);
  if (bpp == 1) {
    if (mv == 255) {
      return cv::Mat(h, w, CV_8UC1, const_cast<std::uint8_t*>(src));
    } else {
      allocate();
      for (std::size_t i = 0; i < n; ++i) {
        if (src[i] > mv) {
          return MakeError(ErrorCode::kParse, "{}: PGM value {} exceeds the maximum {}", source,
                           src[i], mv);
        }
        out[i] = scale8(src[i]);
      }
    }
  } else {
    allocate();
    for (std::size_t i = 0; i < n; ++i) {
      const long v = (static_cast<long>(src[2 * i]) << 8) | src[2 * i + 1];
      if (v > mv) {
        return MakeError(ErrorCode::kParse, "{}: PGM value {} exceeds the maximum {}", source, v,
                         mv);
      }
      out[i] = scale8(v);
    }
  }
  return image;
}

std::string EncodePgm(const cv::Mat& image) {
  FLOORNAV_CHECK(image.type() == CV_8UC1);
  std::string out = fmt::format("P5\n{} {}\n255\n", image.cols, image.rows);
  const std::size_t header = out.size();
  out.resize(header + static_cast<std::size_t>(image.cols) * image.rows);
  for (int r = 0; r < image.rows; ++r) {
    std::memcpy(&out[header + static_cast<std::size_t>(r) * image.cols], image.ptr(r),
                static_cast<std::size_t>(image.cols));
  }
  return out;
}

Expected<void> SaveRosMap(const OccupancyGrid& grid, const std::string& yaml_path) {
  if (auto ok = Validate(grid.geometry()); !ok) return ok;
  if (grid.width() == 0 || grid.height() == 0) {
    return MakeError(ErrorCode::kInvalidArgument, "{}: the map is empty ({}x{} cells)", yaml_path,
                     grid.width(), grid.height());
  }
  const fs::path yaml(yaml_path);
  if (yaml.extension() != ".yaml" && yaml.extension() != ".yml") {
    return MakeError(ErrorCode::kInvalidArgument, "{}: a map file name must end in .yaml",
                     yaml_path);
  }
  const std::string image_name = yaml.stem().string() + ".pgm";
  const fs::path image_path = yaml.parent_path() / image_name;
  // The PGM built in one buffer: header, then rows from the top of the map.
  std::string pgm = fmt::format("P5\n{} {}\n255\n", grid.width(), grid.height());
  const std::size_t header = pgm.size();
  const std::size_t w = static_cast<std::size_t>(grid.width());
  pgm.resize(header + w * grid.height());
  std::uint8_t table[3];
  table[static_cast<int>(CellState::kUnknown)] = 205;
  table[static_cast<int>(CellState::kFree)] = 254;
  table[static_cast<int>(CellState::kOccupied)] = 0;
  const auto& cells = grid.cells();
  for (int y = 0; y < grid.height(); ++y) {
    auto* dst = reinterpret_cast<std::uint8_t*>(&pgm[header + (grid.height() - 1 - y) * w]);
    const CellState* src = &cells[static_cast<std::size_t>(y) * w];
    for (std::size_t x = 0; x < w; ++x) dst[x] = table[static_cast<int>(src[x])];
  }
  const auto& o = grid.geometry().origin;
  const std::string text = fmt::format(
      "image: {}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\n"
      "occupied_thresh: 0.65\nfree_thresh: 0.196\nimage_width: {}\nimage_height: {}\n"
      "image_checksum: {}\n",
      image_name, grid.resolution_m(), o.x, o.y, grid.width(), grid.height(),
      MapImageChecksum(pgm));
  // One pair: the YAML goes to its temporary first, then the image is written and renamed,
  // then the YAML is renamed. A crash in between leaves the old YAML naming a new image, which
  // the reader refuses (image_checksum), never a silently mismatched map.
  Expected<void> image_written;
  auto yaml_written = WriteViaTempFile(yaml_path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) return false;
    image_written = WriteFileAtomic(image_path.string(), pgm);
    return image_written.has_value();
  });
  if (!image_written) return image_written;
  return yaml_written;
}

}  // namespace floornav::mapping
