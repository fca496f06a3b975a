#include "floornav/vision/internal/stages.h"

#include <algorithm>
#include <cmath>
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
  for (int y = 0; y < mask.rows; ++y) {
    uchar* row = mask.ptr<uchar>(y);
    for (int x = 0; x < mask.cols; ++x) row[x] = row[x] == kMark ? 255 : 0;
  }
}

void ColumnScan(cv::Mat& mask, double gap_frac, double smooth_frac) {
  const int gap_px = std::max(1, static_cast<int>(std::lround(gap_frac * mask.rows)));
  std::vector<int> top(mask.cols, mask.rows);
  std::vector<int> gap(mask.cols, 0);
  for (int y = mask.rows - 1; y >= 0; --y) {
    const uchar* row = mask.ptr<uchar>(y);
    for (int x = 0; x < mask.cols; ++x) {
      if (gap[x] > gap_px) continue;
      if (row[x]) {
        gap[x] = 0;
        top[x] = y;
      } else {
        ++gap[x];
      }
    }
  }
  const int half = static_cast<int>(std::lround(smooth_frac * mask.cols / 2.0));
  if (half > 0) {
    std::vector<int> smoothed(top.size()), window;
    for (int x = 0; x < mask.cols; ++x) {
      window.assign(top.begin() + std::max(0, x - half),
                    top.begin() + std::min(mask.cols, x + half + 1));
      std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
      smoothed[x] = window[window.size() / 2];
    }
    top.swap(smoothed);
  }
  for (int y = 0; y < mask.rows; ++y) {
    uchar* row = mask.ptr<uchar>(y);
    for (int x = 0; x < mask.cols; ++x) row[x] = y >= top[x] ? 255 : 0;
  }
}

}  // namespace

namespace {

// Counts the strip's bins; with `paper`, only pixels whose paper classification (255 floor,
// 128 floor by the loose test only, 0 not) lies in [lo, hi].
float AddStrip(const cv::Mat& bins, const cv::Rect& strip, std::vector<float>& hist,
               const cv::Mat* paper, std::uint8_t lo, std::uint8_t hi) {
  float n = 0.0f;
  for (int y = strip.y; y < strip.y + strip.height; ++y) {
    const std::uint16_t* row = bins.ptr<std::uint16_t>(y);
    const std::uint8_t* s = paper ? paper->ptr<std::uint8_t>(y) : nullptr;
    for (int x = strip.x; x < strip.x + strip.width; ++x) {
      if (s && (s[x] < lo || s[x] > hi)) continue;
      hist[row[x]] += 1.0f;
      n += 1.0f;
    }
  }
  return n;
}

// A 3-tap box blur along each colour axis, so near colours share their evidence.
void SmoothHistogram(std::vector<float>& hist, int bins, std::vector<float>& tmp) {
  tmp.resize(hist.size());
  const int n_bins = bins * bins * bins;
  for (int stride = 1; stride < n_bins; stride *= bins) {
    const int outer = n_bins / (stride * bins);
    for (int o = 0; o < outer; ++o) {
      const float* in = hist.data() + static_cast<std::size_t>(o) * stride * bins;
      float* out = tmp.data() + static_cast<std::size_t>(o) * stride * bins;
      for (int level = 0; level < bins; ++level) {
        const float* c = in + level * stride;
        const float* lo = level > 0 ? c - stride : nullptr;
        const float* hi = level + 1 < bins ? c + stride : nullptr;
        float* d = out + level * stride;
        for (int i = 0; i < stride; ++i) {
          d[i] = c[i] + (lo ? lo[i] : 0.0f) + (hi ? hi[i] : 0.0f);
        }
      }
    }
    tmp[n_bins] = hist[n_bins];
    std::swap(hist, tmp);
  }
}

}  // namespace

void ClassifyWithColourModel(const cv::Mat& bins, const SegmentationOptions& o, cv::Mat& mask,
                             std::vector<float>& floor_hist, std::vector<float>& top_hist,
                             std::vector<std::uint8_t>& lut) {
  const int b = o.model_bins;
  const std::size_t n_bins = static_cast<std::size_t>(b) * b * b;
  floor_hist.assign(n_bins + 1, 0.0f);
  top_hist.assign(n_bins + 1, 0.0f);
  lut.assign(n_bins + 1, 0);  // the last bin marks texture edges: never floor
  const cv::Rect image(0, 0, bins.cols, bins.rows);
  const int fw = std::max(1, static_cast<int>(std::lround(o.model_floor_width_frac * bins.cols)));
  const int fh = std::max(1, static_cast<int>(std::lround(o.model_floor_height_frac * bins.rows)));
  const cv::Rect floor_strip = cv::Rect((bins.cols - fw) / 2, bins.rows - fh, fw, fh) & image;
  const int th = static_cast<int>(std::lround(o.model_top_frac * bins.rows));
  const cv::Rect top_strip = cv::Rect(0, 0, bins.cols, th) & image;
  const bool filter_floor = o.model_floor_filter_scale > 0.0;
  float floor_count =
      AddStrip(bins, floor_strip, floor_hist, filter_floor ? &mask : nullptr, 128, 255);
  if (floor_count == 0.0f) floor_count = AddStrip(bins, floor_strip, floor_hist, nullptr, 0, 255);
  const float top_count =
      AddStrip(bins, top_strip, top_hist, o.model_top_filter ? &mask : nullptr, 0, 128);
  std::vector<float> tmp;
  SmoothHistogram(floor_hist, b, tmp);
  SmoothHistogram(top_hist, b, tmp);
  // Shares of each strip (the smoothing spreads every count over 27 bins).
  const float n_floor = std::max(1.0f, 27.0f * floor_count);
  const float n_top = std::max(1.0f, 27.0f * top_count);
  const float ratio = static_cast<float>(o.model_ratio);
  const float min_share = static_cast<float>(o.model_min_share);
  for (std::size_t i = 0; i < n_bins; ++i) {
    const float pf = floor_hist[i] / n_floor, pt = top_hist[i] / n_top;
    lut[i] = (pf >= min_share && pf > ratio * pt) ? 255 : 0;
  }
  mask.create(bins.size(), CV_8UC1);
  for (int y = 0; y < bins.rows; ++y) {
    const std::uint16_t* in = bins.ptr<std::uint16_t>(y);
    std::uint8_t* out = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < bins.cols; ++x) out[x] = lut[in[x]];
  }
}

void PostProcess(cv::Mat& mask, const cv::Rect& patch, const SegmentationOptions& options,
                 cv::Mat& scratch) {
  Morphology(mask, cv::MORPH_OPEN, options.open_px, scratch);
  Morphology(mask, cv::MORPH_CLOSE, options.close_px, scratch);
  if (options.connect_to_reference) KeepConnectedToPatch(mask, patch);
  if (options.column_gap_frac > 0.0)
    ColumnScan(mask, options.column_gap_frac, options.column_smooth_frac);
}

}  // namespace floornav::vision::internal
