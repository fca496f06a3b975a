#include "floornav/vision/internal/stages.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "floornav/core/image_io.h"

namespace floornav::vision::internal {

Expected<cv::Mat> PrepareInput(const cv::Mat& image) {
  if (image.empty()) return MakeError(ErrorCode::kInvalidArgument, "segment: empty image");
  if (image.type() == CV_8UC3) return image;
  auto bgr = ToBgr8(image, "segment");
  if (!bgr) {
    return MakeError(ErrorCode::kInvalidArgument, "{}", bgr.error().message);
  }
  return bgr;
}

cv::Size WorkingSize(cv::Size size, const SegmentationOptions& options) {
  const int d = std::max(1, options.downsample);
  return {std::max(1, size.width / d), std::max(1, size.height / d)};
}

Expected<cv::Rect> ReferencePatch(cv::Size size, const SegmentationOptions& options) {
  if (size.width < options.window_px || size.height < options.window_px) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "segment: image {}x{} (working resolution) is smaller than the {} px window",
                     size.width, size.height, options.window_px);
  }
  const int w = std::max(1, static_cast<int>(std::lround(options.patch_width_frac * size.width)));
  const int h = std::max(1, static_cast<int>(std::lround(options.patch_height_frac * size.height)));
  const int x0 = static_cast<int>(std::lround(options.patch_center_x_frac * size.width - w / 2.0));
  const int y1 =
      size.height - static_cast<int>(std::lround(options.patch_bottom_frac * size.height));
  const cv::Rect patch = cv::Rect(x0, y1 - h, w, h) & cv::Rect(0, 0, size.width, size.height);
  if (patch.area() <= 0) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "segment: the reference patch (centre x {}, bottom {}, {}x{} of the image) "
                     "lies outside the {}x{} image",
                     options.patch_center_x_frac, options.patch_bottom_frac,
                     options.patch_width_frac, options.patch_height_frac, size.width, size.height);
  }
  return patch;
}

namespace {

void Morphology(cv::Mat& mask, int op, int side, cv::Mat& scratch) {
  if (side <= 1) return;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {side, side});
  cv::morphologyEx(mask, scratch, op, kernel);
  std::swap(mask, scratch);
}

// 255 where `row` holds `value`, else 0 (n bytes; vectorised, unlike a loop bounded by a
// Mat member that every uchar store might alias).
FLOORNAV_VISION_SIMD void KeepValue(std::uint8_t* __restrict row, int n, std::uint8_t value) {
  for (int x = 0; x < n; ++x) row[x] = row[x] == value ? 255 : 0;
}

void KeepConnectedToPatch(cv::Mat& mask, const cv::Rect& patch) {
  constexpr uchar kMark = 128;
  for (int y = patch.y; y < patch.y + patch.height; ++y) {
    const uchar* row = mask.ptr<uchar>(y);
    for (int x = patch.x; x < patch.x + patch.width; ++x) {
      if (row[x] == 255) {
        cv::floodFill(mask, cv::Point(x, y), kMark, nullptr, 0, 0, 8 | cv::FLOODFILL_FIXED_RANGE);
      }
    }
  }
  const int cols = mask.cols;
  for (int y = 0; y < mask.rows; ++y) KeepValue(mask.ptr<uchar>(y), cols, kMark);
}

// One row of the bottom-up column scan: a column still open (gap <= gap_px) moves its floor
// top to y on a floor pixel, else grows its gap.
FLOORNAV_VISION_SIMD void ScanRow(const std::uint8_t* __restrict row, int n, int y, int gap_px,
                                  std::int32_t* __restrict top, std::int32_t* __restrict gap) {
  for (int x = 0; x < n; ++x) {
    const bool open = gap[x] <= gap_px;
    const bool floor = row[x] != 0;
    top[x] = open & floor ? y : top[x];
    gap[x] = open ? (floor ? 0 : gap[x] + 1) : gap[x];
  }
}

FLOORNAV_VISION_SIMD void FillBelowTop(std::uint8_t* __restrict row, int n, int y,
                                       const std::int32_t* __restrict top) {
  for (int x = 0; x < n; ++x) row[x] = y >= top[x] ? 255 : 0;
}

void ColumnScan(cv::Mat& mask, double gap_frac, double smooth_frac, double max_fill_frac,
                int extend_px, const FloorColour* floor_colour) {
  const int cols = mask.cols;
  const int gap_px = std::max(1, static_cast<int>(std::lround(gap_frac * mask.rows)));
  std::vector<std::int32_t> top(cols, mask.rows);
  std::vector<std::int32_t> gap(cols, 0);
  for (int y = mask.rows - 1; y >= 0; --y) {
    ScanRow(mask.ptr<uchar>(y), cols, y, gap_px, top.data(), gap.data());
  }
  const int half = static_cast<int>(std::lround(smooth_frac * cols / 2.0));
  const int max_fill = static_cast<int>(std::lround(max_fill_frac * mask.rows));
  if (half > 0) {
    // Sliding median over the window [x - half, x + half] (clipped to the image): a count
    // per top value (0..rows), updated by one value in and one out per column; the median is
    // the element of rank size / 2, as nth_element would pick.
    std::vector<std::int32_t> smoothed(top.size());
    std::vector<int> count(static_cast<std::size_t>(mask.rows) + 1, 0);
    for (int x = 0; x < std::min(cols, half); ++x) ++count[top[x]];
    for (int x = 0; x < cols; ++x) {
      if (x + half < cols) ++count[top[x + half]];
      if (x - half - 1 >= 0) --count[top[x - half - 1]];
      const int size = std::min(cols, x + half + 1) - std::max(0, x - half);
      int v = 0;
      for (int seen = count[0]; seen <= size / 2; seen += count[++v]) {
      }
      // The median may take floor away (a spike up a wall) but adds at most max_fill rows (a
      // deeper notch is a narrow obstacle such as a table leg).
      smoothed[x] = top[x] - v > max_fill ? top[x] : v;
    }
    top.swap(smoothed);
  }
  if (extend_px > 0 && floor_colour) {
    // The texture-edge test's window blurs the floor's border: climb through the
    // floor-coloured pixels it vetoed, at most extend_px.
    for (int x = 0; x < cols; ++x) {
      const int stop = std::max(0, top[x] - extend_px);
      int y = top[x] - 1;
      while (y >= stop && floor_colour->At(y, x)) --y;
      top[x] = y + 1;
    }
  }
  for (int y = 0; y < mask.rows; ++y) FillBelowTop(mask.ptr<uchar>(y), cols, y, top.data());
}

}  // namespace

namespace {

// Counts the strip's bins of the pixels whose classification code (kCode*) lies in [lo, hi];
// texture edges in that range count in the returned total only (their colour is no evidence).
// Branch-free, one increment per pixel: pixels outside the range go to the slot n_bins + 1,
// edges inside it to n_bins + 2 (both emptied again before returning).
float AddStrip(const cv::Mat& bins, const cv::Rect& strip, std::vector<float>& hist, int n_bins,
               const cv::Mat& codes, std::uint8_t lo, std::uint8_t hi) {
  float* h = hist.data();
  const int out_slot = n_bins + 1, edge_slot = n_bins + 2;
  const unsigned range = static_cast<unsigned>(hi - lo);
  const int x0 = strip.x, x1 = strip.x + strip.width;
  for (int y = strip.y; y < strip.y + strip.height; ++y) {
    const std::uint16_t* row = bins.ptr<std::uint16_t>(y);
    const std::uint8_t* s = codes.ptr<std::uint8_t>(y);
    for (int x = x0; x < x1; ++x) {
      const bool in = static_cast<unsigned>(s[x] - lo) <= range;
      const int slot = s[x] == kCodeEdge ? edge_slot : row[x];
      h[in ? slot : out_slot] += 1.0f;
    }
  }
  const float n = static_cast<float>(strip.area()) - h[out_slot];
  h[out_slot] = 0.0f;
  h[edge_slot] = 0.0f;
  return n;
}

// A 3-tap box blur along each colour axis, so near colours share their evidence. The padded
// layout makes each axis one flat pass: a cell's neighbours along the axis of stride `s` are
// i - s and i + s, and the zero border keeps the interior exact (a border cell only collects
// values along the axis just blurred, which later passes along other axes never read into
// the interior).
FLOORNAV_VISION_SIMD void BlurAxis(const float* __restrict in, int n, int s,
                                   float* __restrict out) {
  for (int i = s; i < n - s; ++i) out[i] = in[i - s] + in[i] + in[i + s];
}

void SmoothHistogram(std::vector<float>& hist, int bins, std::vector<float>& tmp) {
  const int p = bins + 2;
  const int n = p * p * p;
  // Only tmp[0] and tmp[n - 1] are read before being written (both padding: zero).
  tmp.resize(hist.size());
  tmp[0] = 0.0f;
  tmp[n - 1] = 0.0f;
  BlurAxis(hist.data(), n, 1, tmp.data());
  BlurAxis(tmp.data(), n, p, hist.data());
  BlurAxis(hist.data(), n, p * p, tmp.data());
  tmp[n] = hist[n];
  std::swap(hist, tmp);
}

FLOORNAV_VISION_SIMD void BuildLut(const float* __restrict floor_hist,
                                   const float* __restrict top_hist, int n, float n_floor,
                                   float n_top, float ratio, float min_share,
                                   std::uint8_t* __restrict lut) {
  for (int i = 0; i < n; ++i) {
    const float pf = floor_hist[i] / n_floor, pt = top_hist[i] / n_top;
    lut[i] = (pf >= min_share) & (pf > ratio * pt) ? 255 : 0;
  }
}

}  // namespace

ModelStrips ModelStripsFor(cv::Size size, const SegmentationOptions& o) {
  const cv::Rect image(0, 0, size.width, size.height);
  const int fw = std::max(1, static_cast<int>(std::lround(o.model_floor_width_frac * size.width)));
  const int fh =
      std::max(1, static_cast<int>(std::lround(o.model_floor_height_frac * size.height)));
  const int th = static_cast<int>(std::lround(o.model_top_frac * size.height));
  return {cv::Rect((size.width - fw) / 2, size.height - fh, fw, fh) & image,
          cv::Rect(0, 0, size.width, th) & image};
}

void ClassifyWithColourModel(const cv::Mat& bins, const SegmentationOptions& o, cv::Mat& mask,
                             ColourModelBuffers& buffers) {
  std::vector<float>& floor_hist = buffers.floor_hist;
  std::vector<float>& top_hist = buffers.top_hist;
  std::vector<float>& tmp = buffers.tmp;
  std::vector<std::uint8_t>& lut = buffers.lut;
  const int b = o.model_bins;
  const int n_bins = (b + 2) * (b + 2) * (b + 2);  // the padded histogram
  // (memset: assign() of floats is a scalar loop.)
  floor_hist.resize(n_bins + 3);
  top_hist.resize(n_bins + 3);
  std::memset(floor_hist.data(), 0, floor_hist.size() * sizeof(float));
  std::memset(top_hist.data(), 0, top_hist.size() * sizeof(float));
  lut.resize(n_bins + 1);
  const ModelStrips strips = ModelStripsFor(bins.size(), o);
  const cv::Rect& floor_strip = strips.floor;
  const cv::Rect& top_strip = strips.top;
  const bool filter_floor = o.model_floor_filter_scale > 0.0;
  float floor_count = AddStrip(bins, floor_strip, floor_hist, n_bins, mask,
                               filter_floor ? kCodeLoose : kCodeEdge, kCodeFloor);
  if (floor_count == 0.0f) {
    floor_count = AddStrip(bins, floor_strip, floor_hist, n_bins, mask, kCodeEdge, kCodeFloor);
  }
  const float top_count = AddStrip(bins, top_strip, top_hist, n_bins, mask, kCodeEdge,
                                   o.model_top_filter ? kCodeLoose : kCodeFloor);
  SmoothHistogram(floor_hist, b, tmp);
  SmoothHistogram(top_hist, b, tmp);
  // Shares of each strip (the smoothing spreads every count over 27 bins).
  const float n_floor = std::max(1.0f, 27.0f * floor_count);
  const float n_top = std::max(1.0f, 27.0f * top_count);
  BuildLut(floor_hist.data(), top_hist.data(), n_bins, n_floor, n_top,
           static_cast<float>(o.model_ratio), static_cast<float>(o.model_min_share), lut.data());
  lut[n_bins] = 0;
  const int cols = bins.cols;
  const std::uint8_t* table = lut.data();
  for (int y = 0; y < bins.rows; ++y) {
    const std::uint16_t* in = bins.ptr<std::uint16_t>(y);
    std::uint8_t* out = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < cols; ++x) out[x] = out[x] == kCodeEdge ? 0 : table[in[x]];
  }
}

void PostProcess(cv::Mat& mask, const cv::Rect& patch, const SegmentationOptions& options,
                 cv::Mat& scratch, const FloorColour* floor_colour) {
  Morphology(mask, cv::MORPH_OPEN, options.open_px, scratch);
  Morphology(mask, cv::MORPH_CLOSE, options.close_px, scratch);
  if (options.connect_to_reference) KeepConnectedToPatch(mask, patch);
  if (options.column_gap_frac > 0.0)
    ColumnScan(mask, options.column_gap_frac, options.column_smooth_frac,
               options.column_smooth_max_fill_frac, options.column_extend_px, floor_colour);
}

}  // namespace floornav::vision::internal
