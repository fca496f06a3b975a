#include "floornav/camera/camera_file.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/LU>
#include <cctype>
#include <cmath>
#include <opencv2/core.hpp>
#include <set>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <vector>

#include "floornav/core/checked.h"
#include "floornav/core/config.h"
#include "floornav/core/file_util.h"
#include "floornav/core/limits.h"

namespace floornav::camera {

Expected<void> Validate(const CameraFileOptions& o) {
  if (!(o.floor_region_fraction >= 0 && o.floor_region_fraction <= 1)) {
    return MakeError(ErrorCode::kConfig, "floor_region_fraction must be in [0, 1], got {}",
                     o.floor_region_fraction);
  }
  return {};
}

namespace {

Expected<void> ValidateLens(const LensModel& lens, std::string_view where) {
  if (!lens.K.allFinite() || !(lens.K(0, 0) > 0) || !(lens.K(1, 1) > 0) ||
      std::abs(lens.K(2, 2) - 1) > 1e-9 || lens.K(1, 0) != 0 || lens.K(2, 0) != 0 ||
      lens.K(2, 1) != 0) {
    return MakeError(ErrorCode::kParse,
                     "{}camera_matrix must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0", where);
  }
  const std::size_t n = lens.distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8) {
    return MakeError(ErrorCode::kParse,
                     "{}distortion_coefficients must have 4, 5 or 8 values (plumb_bob / "
                     "rational_polynomial), got {}",
                     where, n);
  }
  for (double d : lens.distortion) {
    if (!std::isfinite(d)) {
      return MakeError(ErrorCode::kParse, "{}distortion coefficient is not finite", where);
    }
  }
  if (n == 8 && (lens.distortion[5] != 0 || lens.distortion[6] != 0 || lens.distortion[7] != 0)) {
    return MakeError(ErrorCode::kUnsupported,
                     "{}rational distortion (k4..k6 non-zero) is not supported", where);
  }
  return {};
}

YAML::Node MatrixNode(const double* data, int rows, int cols) {
  YAML::Node n(YAML::NodeType::Map);
  n["rows"] = rows;
  n["cols"] = cols;
  YAML::Node d(YAML::NodeType::Sequence);
  for (int i = 0; i < rows * cols; ++i) d.push_back(data[i]);
  d.SetStyle(YAML::EmitterStyle::Flow);
  n["data"] = d;
  return n;
}

YAML::Node Row9(const Eigen::Matrix3d& m) {
  YAML::Node d(YAML::NodeType::Sequence);
  for (int i = 0; i < 9; ++i) d.push_back(m(i / 3, i % 3));
  d.SetStyle(YAML::EmitterStyle::Flow);
  return d;
}

struct Reader {
  std::string source;

  std::string Where(const YAML::Node& n, std::string_view key) const {
    const auto mark = n.Mark();
    if (mark.line >= 0) return fmt::format("{}:{}: {}", source, mark.line + 1, key);
    return fmt::format("{}: {}", source, key);
  }

  Expected<YAML::Node> Child(const YAML::Node& parent, const std::string& key,
                             std::string_view path) const {
    // operator[] on a scalar or a list throws: a key under a non-mapping is a parse error.
    if (!parent.IsMap()) {
      return MakeError(ErrorCode::kParse, "{}: expected a mapping holding '{}'",
                       Where(parent, path), key);
    }
    const YAML::Node n = parent[key];
    if (!n.IsDefined() || n.IsNull()) {
      return MakeError(ErrorCode::kParse, "{}: missing key '{}'", source, path);
    }
    return n;
  }

  Expected<double> Number(const YAML::Node& n, std::string_view path) const {
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) {
      return MakeError(ErrorCode::kParse, "{}: expected a number", Where(n, path));
    }
    if (!std::isfinite(v)) {
      return MakeError(ErrorCode::kParse, "{}: must be a finite number, got {}", Where(n, path),
                       n.Scalar());
    }
    return v;
  }

  Expected<int> Integer(const YAML::Node& n, std::string_view path) const {
    int v = 0;
    if (!n.IsScalar() || !YAML::convert<int>::decode(n, v)) {
      return MakeError(ErrorCode::kParse, "{}: expected an integer", Where(n, path));
    }
    return v;
  }

  Expected<std::vector<double>> Numbers(const YAML::Node& n, std::string_view path,
                                        std::size_t count) const {
    if (!n.IsSequence()) {
      return MakeError(ErrorCode::kParse, "{}: expected a list of numbers", Where(n, path));
    }
    if (count != 0 && n.size() != count) {
      return MakeError(ErrorCode::kParse, "{}: expected {} numbers, got {}", Where(n, path), count,
                       n.size());
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      auto v = Number(n[i], fmt::format("{}[{}]", path, i));
      if (!v) return tl::unexpected(v.error());
      out.push_back(*v);
    }
    return out;
  }

  Expected<Eigen::Matrix3d> Matrix9(const YAML::Node& root, const std::string& key) const {
    auto n = Child(root, key, key);
    if (!n) return tl::unexpected(n.error());
    auto v = Numbers(*n, key, 9);
    if (!v) return tl::unexpected(v.error());
    Eigen::Matrix3d m;
    for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = (*v)[i];
    return m;
  }

  Expected<void> CheckKeys(const YAML::Node& n, std::string_view path,
                           const std::set<std::string>& allowed) const {
    if (!n.IsMap()) return MakeError(ErrorCode::kParse, "{}: expected a mapping", Where(n, path));
    for (const auto& entry : n) {
      const std::string key = entry.first.Scalar();
      if (!allowed.count(key)) {
        return MakeError(ErrorCode::kParse, "{}: unknown key '{}'", Where(entry.first, path), key);
      }
    }
    return {};
  }

  // {rows, cols, data} as in ROS camera_info / ost.yaml.
  Expected<std::vector<double>> RosMatrix(const YAML::Node& n, std::string_view path) const {
    if (!n.IsMap())
      return MakeError(ErrorCode::kParse, "{}: expected {{rows, cols, data}}", Where(n, path));
    auto data = Child(n, "data", fmt::format("{}.data", path));
    if (!data) return tl::unexpected(data.error());
    auto values = Numbers(*data, fmt::format("{}.data", path), 0);
    if (!values) return tl::unexpected(values.error());
    if (n["rows"] && n["cols"]) {
      auto r = Integer(n["rows"], fmt::format("{}.rows", path));
      auto c = Integer(n["cols"], fmt::format("{}.cols", path));
      if (!r) return tl::unexpected(r.error());
      if (!c) return tl::unexpected(c.error());
      if (*r < 0 || *c < 0 ||
          static_cast<std::size_t>(*r) * static_cast<std::size_t>(*c) != values->size()) {
        return MakeError(ErrorCode::kParse, "{}: rows x cols = {}x{} but {} values", Where(n, path),
                         *r, *c, values->size());
      }
    }
    return values;
  }

  Expected<LensModel> Lens(const YAML::Node& n, std::string_view path) const {
    auto km = Child(n, "camera_matrix", fmt::format("{}.camera_matrix", path));
    if (!km) return tl::unexpected(km.error());
    auto k = RosMatrix(*km, fmt::format("{}.camera_matrix", path));
    if (!k) return tl::unexpected(k.error());
    if (k->size() != 9) {
      return MakeError(ErrorCode::kParse, "{}: camera_matrix needs 9 values, got {}",
                       Where(*km, path), k->size());
    }
    LensModel lens;
    for (int i = 0; i < 9; ++i) lens.K(i / 3, i % 3) = (*k)[i];
    if (n["distortion_model"]) {
      const std::string model = n["distortion_model"].Scalar();
      if (model != "plumb_bob" && model != "rational_polynomial") {
        return MakeError(ErrorCode::kUnsupported,
                         "{}: distortion_model '{}' is not supported "
                         "(plumb_bob only)",
                         Where(n["distortion_model"], path), model);
      }
    }
    if (n["distortion_coefficients"]) {
      auto d =
          RosMatrix(n["distortion_coefficients"], fmt::format("{}.distortion_coefficients", path));
      if (!d) return tl::unexpected(d.error());
      lens.distortion = *d;
    }
    if (auto ok = ValidateLens(lens, Where(n, std::string(path) + ": ")); !ok) {
      return tl::unexpected(ok.error());
    }
    return lens;
  }
};

}  // namespace

Expected<void> ValidateCameraFile(const CameraFile& file, const CameraFileOptions& options) {
  const FloorCamera& c = file.camera;
  if (c.width_px <= 0 || c.height_px <= 0) {
    return MakeError(ErrorCode::kInvalidArgument, "image size must be positive, got {}x{}",
                     c.width_px, c.height_px);
  }
  if (auto area = CheckedRasterSize(c.width_px, c.height_px, "image", limits::kMaxImageSidePx,
                                    limits::kMaxImagePixels);
      !area) {
    return tl::unexpected(area.error());
  }
  if (!c.H_image_floor.allFinite() || !c.H_floor_image.allFinite()) {
    return MakeError(ErrorCode::kInvalidArgument, "H_image_floor or H_floor_image is not finite");
  }
  const double scale = c.H_image_floor.norm();
  if (!(scale > 0) || !(std::abs(c.H_image_floor.determinant()) > 1e-12 * scale * scale * scale)) {
    return MakeError(ErrorCode::kInvalidArgument, "H_image_floor is singular (det {:.3g})",
                     c.H_image_floor.determinant());
  }
  // H_floor_image must be the inverse up to scale.
  Eigen::Matrix3d P = c.H_floor_image * c.H_image_floor;
  if (!(std::abs(P(2, 2)) > 0)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "H_floor_image is not the inverse of H_image_floor");
  }
  P /= P(2, 2);
  if ((P - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "H_floor_image is not the inverse of H_image_floor (product differs from "
                     "the identity by {:.2g})",
                     (P - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff());
  }
  if (!IsFinite(c.T_base_floor)) {
    return MakeError(ErrorCode::kInvalidArgument, "floor_to_base is not finite");
  }
  if (c.lens) {
    if (auto ok = ValidateLens(*c.lens, "intrinsics: "); !ok) {
      return MakeError(ErrorCode::kInvalidArgument, "{}", ok.error().message);
    }
  }
  if (auto ok = Validate(file.target); !ok) return ok;
  // The horizon must stay above the bottom region: check the region's four corners (the
  // horizon is a line, so the convex region is below it when its corners are).
  const double w = c.width_px - 1, h = c.height_px - 1;
  const double top = h - options.floor_region_fraction * h;
  for (const Point2 p : {Point2{0, h}, Point2{w, h}, Point2{0, top}, Point2{w, top}}) {
    if (!PixelToFloor(c, p)) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "the horizon crosses the bottom {:.0f}% of the image (pixel ({:.0f}, "
                       "{:.0f}) does not see the floor): wrong H or a camera looking up",
                       100 * options.floor_region_fraction, p.x, p.y);
    }
  }
  return {};
}

std::string CameraFileToYaml(const CameraFile& file) {
  const FloorCamera& c = file.camera;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("floornav camera file: see docs/calibration.md");
  out << YAML::BeginMap;
  out << YAML::Key << "floornav_camera_version" << YAML::Value << 1;
  out << YAML::Key << "date" << YAML::Value << file.date;
  out << YAML::Key << "image_width" << YAML::Value << c.width_px;
  out << YAML::Key << "image_height" << YAML::Value << c.height_px;
  YAML::Node target(YAML::NodeType::Map);
  if (file.target.kind == TargetDescription::Kind::kSquare) {
    target["type"] = "square";
  } else {
    target["type"] = "chessboard";
    target["cols"] = file.target.cols;
    target["rows"] = file.target.rows;
  }
  target["size_m"] = file.target.side_m;
  target.SetStyle(YAML::EmitterStyle::Flow);
  out << YAML::Key << "target" << YAML::Value << target;
  out << YAML::Key << "H_image_floor" << YAML::Value << Row9(c.H_image_floor);
  out << YAML::Key << "H_floor_image" << YAML::Value << Row9(c.H_floor_image);
  if (file.has_floor_to_base) {
    YAML::Node t(YAML::NodeType::Map);
    t["alpha_rad"] = c.T_base_floor.yaw_rad;
    t["dx_m"] = c.T_base_floor.x;
    t["dy_m"] = c.T_base_floor.y;
    t.SetStyle(YAML::EmitterStyle::Flow);
    out << YAML::Key << "floor_to_base" << YAML::Value << t;
  }
  if (file.phase1) {
    const auto& p = *file.phase1;
    YAML::Node n(YAML::NodeType::Map);
    n["images"] = p.images;
    n["segment_rms_mm"] = p.segment_rms_mm;
    n["segment_max_mm"] = p.segment_max_mm;
    n["reprojection_rms_px"] = p.reprojection_rms_px;
    n["reprojection_max_px"] = p.reprojection_max_px;
    out << YAML::Key << "phase1" << YAML::Value << n;
  }
  if (file.phase2) {
    const auto& p = *file.phase2;
    YAML::Node n(YAML::NodeType::Map);
    n["views"] = p.views;
    n["spread_rms_mm"] = p.spread_rms_mm;
    n["spread_max_mm"] = p.spread_max_mm;
    n["rotation_span_deg"] = p.rotation_span_deg;
    n["alpha_sigma_deg"] = p.alpha_sigma_deg;
    n["dx_sigma_mm"] = p.dx_sigma_mm;
    n["dy_sigma_mm"] = p.dy_sigma_mm;
    out << YAML::Key << "phase2" << YAML::Value << n;
  }
  if (c.lens) {
    YAML::Node n(YAML::NodeType::Map);
    // Row-major, as ROS and OpenCV write it (Eigen stores column-major).
    std::vector<double> k(9);
    for (int i = 0; i < 9; ++i) k[i] = c.lens->K(i / 3, i % 3);
    n["camera_matrix"] = MatrixNode(k.data(), 3, 3);
    n["distortion_model"] = "plumb_bob";
    n["distortion_coefficients"] =
        MatrixNode(c.lens->distortion.data(), 1, static_cast<int>(c.lens->distortion.size()));
    out << YAML::Key << "intrinsics" << YAML::Value << n;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

Expected<CameraFile> CameraFileFromYaml(const std::string& text, std::string_view source,
                                        const CameraFileOptions& options) {
  auto parsed = config::ParseYaml(text, source);
  if (!parsed) return tl::unexpected(parsed.error());
  const YAML::Node root = *parsed;
  Reader rd{std::string(source)};
  if (!root.IsMap()) {
    return MakeError(ErrorCode::kParse, "{}: not a floornav camera file (expected a mapping)",
                     source);
  }
  if (auto ok = rd.CheckKeys(
          root, "camera file",
          {"floornav_camera_version", "date", "image_width", "image_height", "target",
           "H_image_floor", "H_floor_image", "floor_to_base", "phase1", "phase2", "intrinsics"});
      !ok) {
    return tl::unexpected(ok.error());
  }
  auto version_node = rd.Child(root, "floornav_camera_version", "floornav_camera_version");
  if (!version_node) return tl::unexpected(version_node.error());
  auto version = rd.Integer(*version_node, "floornav_camera_version");
  if (!version) return tl::unexpected(version.error());
  if (*version != 1) {
    return MakeError(ErrorCode::kUnsupported,
                     "{}: floornav_camera_version {} is not supported "
                     "(this floornav reads version 1)",
                     source, *version);
  }
  CameraFile file;
  if (root["date"]) file.date = root["date"].Scalar();
  for (const auto& [key, out] : {std::pair<const char*, int*>{"image_width", &file.camera.width_px},
                                 {"image_height", &file.camera.height_px}}) {
    auto n = rd.Child(root, key, key);
    if (!n) return tl::unexpected(n.error());
    auto v = rd.Integer(*n, key);
    if (!v) return tl::unexpected(v.error());
    if (*v <= 0) {
      return MakeError(ErrorCode::kParse, "{}: must be positive, got {}", rd.Where(*n, key), *v);
    }
    if (*v > limits::kMaxImageSidePx) {
      return MakeError(ErrorCode::kParse, "{}: {} is outside the limit of 1..{} pixels",
                       rd.Where(*n, key), *v, limits::kMaxImageSidePx);
    }
    *out = *v;
  }
  if (auto area = CheckedRasterSize(file.camera.width_px, file.camera.height_px, "image",
                                    limits::kMaxImageSidePx, limits::kMaxImagePixels);
      !area) {
    return MakeError(ErrorCode::kParse, "{}: {}", source, area.error().message);
  }
  {
    auto t = rd.Child(root, "target", "target");
    if (!t) return tl::unexpected(t.error());
    if (auto ok = rd.CheckKeys(*t, "target", {"type", "size_m", "cols", "rows"}); !ok) {
      return tl::unexpected(ok.error());
    }
    const std::string type = (*t)["type"] ? (*t)["type"].Scalar() : "";
    auto size_node = rd.Child(*t, "size_m", "target.size_m");
    if (!size_node) return tl::unexpected(size_node.error());
    auto size = rd.Number(*size_node, "target.size_m");
    if (!size) return tl::unexpected(size.error());
    if (type == "square") {
      file.target = TargetDescription::Square(*size);
    } else if (type == "chessboard") {
      auto cn = rd.Child(*t, "cols", "target.cols");
      auto rn = rd.Child(*t, "rows", "target.rows");
      if (!cn) return tl::unexpected(cn.error());
      if (!rn) return tl::unexpected(rn.error());
      auto cols = rd.Integer(*cn, "target.cols");
      auto rows = rd.Integer(*rn, "target.rows");
      if (!cols) return tl::unexpected(cols.error());
      if (!rows) return tl::unexpected(rows.error());
      file.target = TargetDescription::Chessboard(*cols, *rows, *size);
    } else {
      return MakeError(ErrorCode::kParse, "{}: must be 'square' or 'chessboard', got '{}'",
                       rd.Where(*t, "target.type"), type);
    }
    if (auto ok = Validate(file.target); !ok) {
      return MakeError(ErrorCode::kParse, "{}: {}", rd.Where(*t, "target"), ok.error().message);
    }
  }
  auto H = rd.Matrix9(root, "H_image_floor");
  if (!H) return tl::unexpected(H.error());
  auto Hinv = rd.Matrix9(root, "H_floor_image");
  if (!Hinv) return tl::unexpected(Hinv.error());
  file.camera.H_image_floor = *H;
  file.camera.H_floor_image = *Hinv;
  if (root["floor_to_base"]) {
    const YAML::Node t = root["floor_to_base"];
    if (auto ok = rd.CheckKeys(t, "floor_to_base", {"alpha_rad", "dx_m", "dy_m"}); !ok) {
      return tl::unexpected(ok.error());
    }
    double v[3];
    const char* keys[3] = {"alpha_rad", "dx_m", "dy_m"};
    for (int i = 0; i < 3; ++i) {
      const std::string path = std::string("floor_to_base.") + keys[i];
      auto n = rd.Child(t, keys[i], path);
      if (!n) return tl::unexpected(n.error());
      auto x = rd.Number(*n, path);
      if (!x) return tl::unexpected(x.error());
      if (auto ok = CheckedMagnitude(*x, path, limits::kMaxCoordinateM); !ok) {
        return MakeError(ErrorCode::kParse, "{}: {}", rd.Where(*n, ""), ok.error().message);
      }
      v[i] = *x;
    }
    file.camera.T_base_floor = Pose2{v[1], v[2], v[0]};
    file.has_floor_to_base = true;
  }
  auto read_summary = [&](const char* key, auto& summary, auto&& fields) -> Expected<void> {
    if (!root[key]) return {};
    const YAML::Node n = root[key];
    if (!n.IsMap()) return MakeError(ErrorCode::kParse, "{}: expected a mapping", rd.Where(n, key));
    std::remove_reference_t<decltype(*summary)> s;
    for (const auto& [name, ptr_d, ptr_i] : fields(s)) {
      const YAML::Node v = n[name];
      if (!v) continue;
      const std::string path = std::string(key) + "." + name;
      if (ptr_i) {
        auto x = rd.Integer(v, path);
        if (!x) return tl::unexpected(x.error());
        *ptr_i = *x;
      } else {
        auto x = rd.Number(v, path);
        if (!x) return tl::unexpected(x.error());
        *ptr_d = *x;
      }
    }
    summary = s;
    return {};
  };
  using Field = std::tuple<const char*, double*, int*>;
  if (auto ok = read_summary("phase1", file.phase1,
                             [](Phase1Summary& s) {
                               return std::vector<Field>{
                                   {"images", nullptr, &s.images},
                                   {"segment_rms_mm", &s.segment_rms_mm, nullptr},
                                   {"segment_max_mm", &s.segment_max_mm, nullptr},
                                   {"reprojection_rms_px", &s.reprojection_rms_px, nullptr},
                                   {"reprojection_max_px", &s.reprojection_max_px, nullptr}};
                             });
      !ok) {
    return tl::unexpected(ok.error());
  }
  if (auto ok = read_summary("phase2", file.phase2,
                             [](Phase2Summary& s) {
                               return std::vector<Field>{
                                   {"views", nullptr, &s.views},
                                   {"spread_rms_mm", &s.spread_rms_mm, nullptr},
                                   {"spread_max_mm", &s.spread_max_mm, nullptr},
                                   {"rotation_span_deg", &s.rotation_span_deg, nullptr},
                                   {"alpha_sigma_deg", &s.alpha_sigma_deg, nullptr},
                                   {"dx_sigma_mm", &s.dx_sigma_mm, nullptr},
                                   {"dy_sigma_mm", &s.dy_sigma_mm, nullptr}};
                             });
      !ok) {
    return tl::unexpected(ok.error());
  }
  if (root["intrinsics"]) {
    auto lens = rd.Lens(root["intrinsics"], "intrinsics");
    if (!lens) return tl::unexpected(lens.error());
    file.camera.lens = *lens;
  }
  if (auto ok = ValidateCameraFile(file, options); !ok) {
    return MakeError(ErrorCode::kInvalidArgument, "{}: {}", source, ok.error().message);
  }
  // Normalise the sign convention (w > 0 in front) without changing the mapping.
  auto made = MakeFloorCamera(file.camera.width_px, file.camera.height_px,
                              file.camera.H_image_floor, file.camera.T_base_floor);
  if (!made) return MakeError(ErrorCode::kInvalidArgument, "{}: {}", source, made.error().message);
  made->lens = file.camera.lens;
  file.camera = *made;
  return file;
}

Expected<void> SaveCameraFile(const std::string& path, const CameraFile& file,
                              const CameraFileOptions& options) {
  if (auto ok = ValidateCameraFile(file, options); !ok) {
    return MakeError(ok.error().code, "{}: not written: {}", path, ok.error().message);
  }
  return WriteFileAtomic(path, CameraFileToYaml(file));
}

Expected<CameraFile> LoadCameraFile(const std::string& path, const CameraFileOptions& options) {
  auto text = ReadFile(path);
  if (!text) return tl::unexpected(text.error());
  return CameraFileFromYaml(*text, path, options);
}

namespace {

// The size an import states, when it states one: 0 (unknown) or 1..kMaxImageSidePx.
Expected<int> ImportedSide(double value, const std::string& path, const char* key) {
  if (value == 0) return 0;
  auto side = CheckedToInt(value, key, limits::kMaxImageSidePx);
  if (!side || *side < 0) {
    return MakeError(ErrorCode::kParse, "{}: {} = {} is outside the limit of 1..{} pixels", path,
                     key, value, limits::kMaxImageSidePx);
  }
  return side;
}

// An opencv-matrix node states its rows and cols, which OpenCV allocates before reading the
// data: a lens matrix is at most 16 values, so anything larger is refused first.
Expected<void> CheckSmallMatrix(const cv::FileNode& node, const std::string& path,
                                const char* key) {
  if (!node.isMap()) return {};  // a plain list: its size is what the file holds
  for (const char* side : {"rows", "cols"}) {
    const cv::FileNode n = node[side];
    const double v = n.isInt() || n.isReal() ? static_cast<double>(n) : -1;
    if (!(v >= 1 && v <= 16)) {
      return MakeError(ErrorCode::kParse, "{}: {}.{} must be 1..16, got {}", path, key, side,
                       n.isString() ? n.string() : fmt::format("{}", v));
    }
  }
  return {};
}

// `<?xml version="1.0"?>` or `<?xml version="1.0" encoding="NAME"?>` at the start, NAME of
// letters, digits, '-' and '_'.
bool HasOpenCvXmlProlog(std::string_view text) {
  constexpr std::string_view kStart = "<?xml version=\"1.0\"";
  if (!text.starts_with(kStart)) return false;
  text.remove_prefix(kStart.size());
  constexpr std::string_view kEncoding = " encoding=\"";
  if (text.starts_with(kEncoding)) {
    text.remove_prefix(kEncoding.size());
    std::size_t n = 0;
    while (n < text.size() && n < 64 &&
           (std::isalnum(static_cast<unsigned char>(text[n])) || text[n] == '-' || text[n] == '_'))
      ++n;
    if (n == 0 || n >= text.size() || text[n] != '"') return false;
    text.remove_prefix(n + 1);
  }
  return text.starts_with("?>");
}

Expected<Intrinsics> IntrinsicsFromFileStorage(const std::string& text, const std::string& path) {
  // OpenCV's in-memory parser reads past a NUL byte (a crash, found by fuzzing); a YAML or XML
  // text never holds one.
  if (text.find('\0') != std::string::npos) {
    return MakeError(ErrorCode::kParse, "{}: not a text file (holds a NUL byte)", path);
  }
  // Its XML parser also reads through a null pointer on a malformed prolog (found by fuzzing):
  // an XML file must open with the prolog OpenCV writes.
  if (text.rfind("<?xml", 0) == 0 && !HasOpenCvXmlProlog(text)) {
    return MakeError(ErrorCode::kParse,
                     "{}: an OpenCV XML file must begin with <?xml version=\"1.0\"?> (optionally "
                     "with an encoding=\"...\" attribute)",
                     path);
  }
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) {
      return MakeError(ErrorCode::kParse, "{}: not a readable OpenCV FileStorage file", path);
    }
    cv::Mat K, D;
    std::string k_key, d_key;
    for (const char* key : {"camera_matrix", "cameraMatrix", "K", "M1", "M"}) {
      if (!fs[key].empty()) {
        if (auto ok = CheckSmallMatrix(fs[key], path, key); !ok) return tl::unexpected(ok.error());
        fs[key] >> K;
        k_key = key;
        break;
      }
    }
    for (const char* key :
         {"distortion_coefficients", "distCoeffs", "dist_coeffs", "D", "D1", "distortion"}) {
      if (!fs[key].empty()) {
        if (auto ok = CheckSmallMatrix(fs[key], path, key); !ok) return tl::unexpected(ok.error());
        fs[key] >> D;
        d_key = key;
        break;
      }
    }
    if (K.empty()) {
      return MakeError(ErrorCode::kParse,
                       "{}: no camera matrix (looked for camera_matrix, cameraMatrix, K, M1, M)",
                       path);
    }
    if (K.rows != 3 || K.cols != 3) {
      return MakeError(ErrorCode::kParse, "{}: {} must be 3x3, got {}x{}", path, k_key, K.rows,
                       K.cols);
    }
    Intrinsics out;
    K.convertTo(K, CV_64F);
    for (int i = 0; i < 9; ++i) out.lens.K(i / 3, i % 3) = K.at<double>(i / 3, i % 3);
    if (!D.empty()) {
      D.convertTo(D, CV_64F);
      D = D.reshape(1, 1);
      for (int i = 0; i < D.cols; ++i) out.lens.distortion.push_back(D.at<double>(0, i));
    }
    for (auto [key, side] : {std::pair<const char*, int*>{"image_width", &out.width_px},
                             {"image_height", &out.height_px}}) {
      if (fs[key].empty()) continue;
      if (!fs[key].isInt() && !fs[key].isReal()) {
        return MakeError(ErrorCode::kParse, "{}: {} must be a number", path, key);
      }
      auto v = ImportedSide(static_cast<double>(fs[key]), path, key);
      if (!v) return tl::unexpected(v.error());
      *side = *v;
    }
    if (auto ok = ValidateLens(out.lens, path + ": "); !ok) return tl::unexpected(ok.error());
    return out;
  } catch (const std::exception& e) {
    // cv::Exception, and the std::length_error OpenCV's parser lets escape on some inputs.
    return MakeError(ErrorCode::kParse, "{}: cannot parse as OpenCV FileStorage: {}", path,
                     e.what());
  }
}

}  // namespace

Expected<Intrinsics> LoadIntrinsics(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return tl::unexpected(text.error());
  return ParseIntrinsics(*text, path);
}

Expected<Intrinsics> ParseIntrinsics(const std::string& text, const std::string& path) {
  const bool opencv = text.rfind("%YAML", 0) == 0 || text.rfind("<?xml", 0) == 0 ||
                      text.find("<opencv_storage>") != std::string::npos;
  if (opencv) return IntrinsicsFromFileStorage(text, path);
  auto parsed = config::ParseYaml(text, path);
  if (!parsed) return tl::unexpected(parsed.error());
  if (!parsed->IsMap()) {
    return MakeError(ErrorCode::kParse, "{}: expected a ROS camera_info YAML mapping", path);
  }
  Reader rd{path};
  auto lens = rd.Lens(*parsed, "");
  if (!lens) return tl::unexpected(lens.error());
  Intrinsics out;
  out.lens = *lens;
  if ((*parsed)["image_width"]) {
    auto w = rd.Integer((*parsed)["image_width"], "image_width");
    if (!w) return tl::unexpected(w.error());
    auto side = ImportedSide(*w, path, "image_width");
    if (!side) return tl::unexpected(side.error());
    out.width_px = *side;
  }
  if ((*parsed)["image_height"]) {
    auto h = rd.Integer((*parsed)["image_height"], "image_height");
    if (!h) return tl::unexpected(h.error());
    auto side = ImportedSide(*h, path, "image_height");
    if (!side) return tl::unexpected(side.error());
    out.height_px = *side;
  }
  return out;
}

}  // namespace floornav::camera
