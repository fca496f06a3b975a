#include "floornav/vision/floor_segmenter.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "floornav/core/check.h"
#include "floornav/vision/internal/fast_segmenter.h"
#include "floornav/vision/internal/learned_segmenter.h"
#include "floornav/vision/internal/stages.h"

namespace floornav::vision {

namespace {

struct Profile {
  const char* name;
  // The switches a named profile fixes.
  int downsample;
  bool connect_to_reference;
  double column_gap_frac;
  double column_smooth_frac;
  int column_extend_px;
  double shadow_tolerance;
  double reflection_tolerance;
  double temporal_weight;
  bool colour_model;
  double edge_moment;
};

// "default" must stay the best-scoring profile on the real photos (docs/vision.md).
// clang-format off
constexpr Profile kProfiles[] = {
    // name          down connect column smooth extend shadow reflect temporal model edge
    {"paper",        1,   false,  0.0,   0.0,   0,     1.0,   1.0,    0.0,     false, 1.0},
    {"connected",    1,   true,   0.0,   0.0,   0,     1.0,   1.0,    0.0,     false, 1.0},
    {"column",       1,   true,   0.05,  0.2,   0,     1.0,   1.0,    0.0,     false, 1.0},
    {"shadow",       1,   true,   0.0,   0.0,   0,     2.0,   1.5,    0.0,     false, 1.0},
    {"temporal",     1,   true,   0.0,   0.0,   0,     1.0,   1.0,    0.7,     false, 1.0},
    {"edges",        1,   true,   0.0,   0.0,   0,     1.0,   1.0,    0.0,     false, 0.1},
    {"model",        1,   true,   0.0,   0.0,   0,     1.0,   1.0,    0.0,     true,  1.0},
    {"model-column", 1,   true,   0.05,  0.2,   0,     1.0,   1.0,    0.0,     true,  1.0},
    {"default",      2,   true,   0.05,  0.2,   5,     1.0,   1.0,    0.0,     true,  0.05},
};
// clang-format on

// The network profile (docs/vision.md); its statistics switches stay as given.
constexpr const char* kLearnedProfile = "learned";

template <class... Args>
Expected<void> Invalid(fmt::format_string<Args...> format, Args&&... args) {
  return MakeError(ErrorCode::kConfig, format, std::forward<Args>(args)...);
}

}  // namespace

std::vector<std::string> ProfileNames() {
  std::vector<std::string> names;
  for (const auto& p : kProfiles) names.emplace_back(p.name);
  names.emplace_back(kLearnedProfile);
  names.emplace_back("custom");
  return names;
}

Expected<double> FloorReferenceTopRow(cv::Size size, const SegmentationOptions& options) {
  const cv::Size working = internal::WorkingSize(size, options);
  auto patch = internal::ReferencePatch(working, options);
  if (!patch) return tl::unexpected(patch.error());
  int top = patch->y;
  if (options.colour_model) top = std::min(top, internal::ModelStripsFor(working, options).floor.y);
  return top * static_cast<double>(size.height) / working.height;
}

Expected<SegmentationOptions> ResolveProfile(const SegmentationOptions& options) {
  if (options.profile == "custom") return options;
  if (options.profile == kLearnedProfile) {
    SegmentationOptions o = options;
    o.network = true;
    return o;
  }
  for (const auto& p : kProfiles) {
    if (options.profile != p.name) continue;
    SegmentationOptions o = options;
    o.network = false;
    o.downsample = p.downsample;
    o.connect_to_reference = p.connect_to_reference;
    o.column_gap_frac = p.column_gap_frac;
    o.column_smooth_frac = p.column_smooth_frac;
    o.column_extend_px = p.column_extend_px;
    o.shadow_tolerance = p.shadow_tolerance;
    o.reflection_tolerance = p.reflection_tolerance;
    o.temporal_weight = p.temporal_weight;
    o.colour_model = p.colour_model;
    o.edge_moment = p.edge_moment;
    return o;
  }
  std::string names;
  for (const auto& n : ProfileNames()) names += (names.empty() ? "" : ", ") + n;
  return MakeError(ErrorCode::kInvalidArgument, "vision.profile: unknown profile '{}' (known: {})",
                   options.profile, names);
}

Expected<void> Validate(const SegmentationOptions& o) {
  if (auto p = ResolveProfile(o); !p) return Invalid("{}", p.error().message);
  if (o.window_px < 3 || o.window_px % 2 == 0 || o.window_px > 63) {
    return Invalid("window_px must be odd and in [3, 63], got {}", o.window_px);
  }
  if (o.stride_px < 1 || o.stride_px > 64) {
    return Invalid("stride_px must be in [1, 64], got {}", o.stride_px);
  }
  if (o.downsample < 1 || o.downsample > 16) {
    return Invalid("downsample must be in [1, 16], got {}", o.downsample);
  }
  const std::pair<const char*, double> fractions[] = {
      {"patch_width_frac", o.patch_width_frac},
      {"patch_height_frac", o.patch_height_frac},
      {"patch_center_x_frac", o.patch_center_x_frac},
      {"patch_bottom_frac", o.patch_bottom_frac},
      {"min_saturation", o.min_saturation},
      {"column_gap_frac", o.column_gap_frac},
      {"column_smooth_frac", o.column_smooth_frac},
      {"column_smooth_max_fill_frac", o.column_smooth_max_fill_frac},
      {"temporal_weight", o.temporal_weight},
      {"model_floor_height_frac", o.model_floor_height_frac},
      {"model_floor_width_frac", o.model_floor_width_frac},
      {"model_top_frac", o.model_top_frac},
      {"model_min_share", o.model_min_share},
      {"edge_moment", o.edge_moment}};
  for (const auto& [name, value] : fractions) {
    if (!(value >= 0.0 && value <= 1.0))
      return Invalid("{} must be in [0, 1], got {}", name, value);
  }
  if (!(o.patch_width_frac > 0.0 && o.patch_height_frac > 0.0)) {
    return Invalid("the reference patch must have a positive size, got {} x {}", o.patch_width_frac,
                   o.patch_height_frac);
  }
  if (o.patch_bottom_frac + o.patch_height_frac > 1.0 + 1e-9) {
    return Invalid("the reference patch (bottom {} + height {}) lies above the image",
                   o.patch_bottom_frac, o.patch_height_frac);
  }
  const std::pair<const char*, double> nonnegative[] = {
      {"a_lightness", o.a_lightness},
      {"b_lightness", o.b_lightness},
      {"a_hue_deg", o.a_hue_deg},
      {"b_hue_deg", o.b_hue_deg},
      {"shadow_tolerance", o.shadow_tolerance},
      {"reflection_tolerance", o.reflection_tolerance}};
  for (const auto& [name, value] : nonnegative) {
    if (!(value >= 0.0 && value < 1e6)) return Invalid("{} must be >= 0, got {}", name, value);
  }
  if (o.open_px < 0 || o.open_px > 63 || o.close_px < 0 || o.close_px > 63) {
    return Invalid("open_px and close_px must be in [0, 63], got {} and {}", o.open_px, o.close_px);
  }
  if (o.model_bins < 2 || o.model_bins > 38) {  // (bins + 2)^3 + 1 indices fit 16 bits
    return Invalid("model_bins must be in [2, 38], got {}", o.model_bins);
  }
  if (!(o.model_floor_filter_scale >= 0.0 && o.model_floor_filter_scale < 1e6)) {
    return Invalid("model_floor_filter_scale must be >= 0, got {}", o.model_floor_filter_scale);
  }
  if (!(o.model_ratio >= 0.0 && o.model_ratio < 1e6)) {
    return Invalid("model_ratio must be >= 0, got {}", o.model_ratio);
  }
  if (!(o.model_floor_height_frac > 0.0 && o.model_floor_width_frac > 0.0)) {
    return Invalid("the colour model's floor strip must have a positive size");
  }
  if (o.column_extend_px < 0 || o.column_extend_px > 1000) {
    return Invalid("column_extend_px must be in [0, 1000], got {}", o.column_extend_px);
  }
  if (o.network_width_px < 16 || o.network_width_px > 4096 || o.network_width_px % 16 != 0 ||
      o.network_height_px < 16 || o.network_height_px > 4096 || o.network_height_px % 16 != 0) {
    return Invalid(
        "network_width_px and network_height_px must be multiples of 16 in [16, 4096], "
        "got {} and {}",
        o.network_width_px, o.network_height_px);
  }
  if (!(o.network_threshold > 0.0 && o.network_threshold < 1.0)) {
    return Invalid("network_threshold must be in (0, 1), got {}", o.network_threshold);
  }
  if (o.threads < 1 || o.threads > 64)
    return Invalid("threads must be in [1, 64], got {}", o.threads);
  return {};
}

struct FloorSegmenter::Impl {
  explicit Impl(const SegmentationOptions& o) : options(o), fast(o) {
    if (o.network) learned.emplace(o);
  }
  SegmentationOptions options;
  internal::FastSegmenter fast;
  std::optional<internal::LearnedSegmenter> learned;  // the learned profile only
  DebugImages debug;
};

namespace {
SegmentationOptions CheckedResolve(const SegmentationOptions& options) {
  FLOORNAV_CHECK_MSG(Validate(options).has_value(), "FloorSegmenter: invalid options");
  return *ResolveProfile(options);
}
}  // namespace

FloorSegmenter::FloorSegmenter(SegmentationOptions options)
    : impl_(std::make_unique<Impl>(CheckedResolve(options))) {}
FloorSegmenter::~FloorSegmenter() = default;
FloorSegmenter::FloorSegmenter(FloorSegmenter&&) noexcept = default;
FloorSegmenter& FloorSegmenter::operator=(FloorSegmenter&&) noexcept = default;

Expected<cv::Mat> FloorSegmenter::Segment(const cv::Mat& bgr) {
  DebugImages* debug = impl_->options.keep_debug ? &impl_->debug : nullptr;
  if (impl_->learned) return impl_->learned->Segment(bgr, debug);
  return impl_->fast.Segment(bgr, debug);
}
void FloorSegmenter::Reset() { impl_->fast.Reset(); }
const SegmentationOptions& FloorSegmenter::options() const { return impl_->options; }
const DebugImages& FloorSegmenter::LastDebug() const { return impl_->debug; }

MaskScore ScoreMask(const cv::Mat& mask, const cv::Mat& truth) {
  FLOORNAV_CHECK(mask.type() == CV_8UC1 && truth.type() == CV_8UC1);
  FLOORNAV_CHECK(mask.size() == truth.size());
  long tp = 0, fp = 0, fn = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const uchar* m = mask.ptr<uchar>(y);
    const uchar* t = truth.ptr<uchar>(y);
    for (int x = 0; x < mask.cols; ++x) {
      const bool pm = m[x] > 127, pt = t[x] > 127;
      tp += pm && pt;
      fp += pm && !pt;
      fn += !pm && pt;
    }
  }
  MaskScore s;
  s.iou = tp + fp + fn == 0 ? 1.0 : static_cast<double>(tp) / static_cast<double>(tp + fp + fn);
  s.precision = tp + fp == 0 ? 1.0 : static_cast<double>(tp) / static_cast<double>(tp + fp);
  s.recall = tp + fn == 0 ? 1.0 : static_cast<double>(tp) / static_cast<double>(tp + fn);
  return s;
}

double MaskAgreement(const cv::Mat& a, const cv::Mat& b) {
  FLOORNAV_CHECK(a.type() == CV_8UC1 && b.type() == CV_8UC1 && a.size() == b.size());
  if (a.empty()) return 1.0;
  long same = 0;
  for (int y = 0; y < a.rows; ++y) {
    const uchar* pa = a.ptr<uchar>(y);
    const uchar* pb = b.ptr<uchar>(y);
    for (int x = 0; x < a.cols; ++x) same += (pa[x] > 127) == (pb[x] > 127);
  }
  return static_cast<double>(same) / static_cast<double>(a.total());
}

cv::Mat MakeOverlay(const cv::Mat& bgr, const cv::Mat& mask) {
  FLOORNAV_CHECK(bgr.type() == CV_8UC3 && mask.type() == CV_8UC1 && bgr.size() == mask.size());
  cv::Mat out = bgr.clone();
  for (int y = 0; y < out.rows; ++y) {
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < out.cols; ++x) {
      if (m[x] > 127) {
        o[x] = cv::Vec3b(static_cast<uchar>(o[x][0] / 2), static_cast<uchar>(o[x][1] / 2 + 127),
                         static_cast<uchar>(o[x][2] / 2));
      }
    }
  }
  // Outline the floor boundary in red so thin mistakes show.
  cv::Mat edges;
  cv::morphologyEx(mask, edges, cv::MORPH_GRADIENT, cv::Mat());
  out.setTo(cv::Scalar(0, 0, 255), edges > 127);
  return out;
}

}  // namespace floornav::vision
