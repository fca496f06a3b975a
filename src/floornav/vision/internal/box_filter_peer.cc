#include "floornav/vision/internal/box_filter_peer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "floornav/vision/internal/fast_segmenter.h"
#include "floornav/vision/internal/stages.h"

namespace floornav::vision::internal {
namespace {

// Window mean and normalised 4th-order central moment per channel at every pixel: the node
// statistics of the stride grid, interpolated bilinearly (along x, then along y).
struct PixelStatistics {
  cv::Mat mean;    // CV_32FC3, grey levels
  cv::Mat moment;  // CV_32FC3, in [0, 1] (each channel divided by its largest node moment)
};

PixelStatistics StrideGridStatistics(const cv::Mat& work, const SegmentationOptions& o) {
  // Centred on 128 so that the fourth powers keep float precision.
  cv::Mat v;
  work.convertTo(v, CV_32FC3, 1.0, -128.0);
  const cv::Mat v2 = v.mul(v);
  const cv::Mat v3 = v2.mul(v);
  const cv::Mat v4 = v2.mul(v2);
  const cv::Size window(o.window_px, o.window_px);
  cv::Mat e1, e2, e3, e4;
  cv::boxFilter(v, e1, -1, window, {-1, -1}, true, cv::BORDER_REFLECT_101);
  cv::boxFilter(v2, e2, -1, window, {-1, -1}, true, cv::BORDER_REFLECT_101);
  cv::boxFilter(v3, e3, -1, window, {-1, -1}, true, cv::BORDER_REFLECT_101);
  cv::boxFilter(v4, e4, -1, window, {-1, -1}, true, cv::BORDER_REFLECT_101);

  GridAxis ax, ay;
  ax.Build(work.cols, o.stride_px);
  ay.Build(work.rows, o.stride_px);
  const int nx = static_cast<int>(ax.nodes.size());
  const int ny = static_cast<int>(ay.nodes.size());
  cv::Mat node_mean(ny, nx, CV_32FC3), node_moment(ny, nx, CV_32FC3);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int y = ay.nodes[j], x = ax.nodes[i];
      const cv::Vec3f a1 = e1.at<cv::Vec3f>(y, x), a2 = e2.at<cv::Vec3f>(y, x);
      const cv::Vec3f a3 = e3.at<cv::Vec3f>(y, x), a4 = e4.at<cv::Vec3f>(y, x);
      for (int c = 0; c < 3; ++c) {
        const float s = a1[c] * a1[c];
        const float m = a4[c] - 4.0f * a1[c] * a3[c] + 6.0f * s * a2[c] - 3.0f * s * s;
        node_moment.at<cv::Vec3f>(j, i)[c] = std::max(m, 0.0f);
        node_mean.at<cv::Vec3f>(j, i)[c] = a1[c] + 128.0f;
      }
    }
  }
  std::vector<cv::Mat> channels;
  cv::split(node_moment, channels);
  for (auto& m : channels) {
    double max_m = 0.0;
    cv::minMaxLoc(m, nullptr, &max_m);
    m = max_m > 1e-3 ? m / max_m : cv::Mat::zeros(m.size(), m.type());
  }
  cv::merge(channels, node_moment);

  auto expand = [&](const cv::Mat& node) {
    cv::Mat rows(ny, work.cols, CV_32FC3), out(work.size(), CV_32FC3);
    for (int j = 0; j < ny; ++j) {
      const cv::Vec3f* n = node.ptr<cv::Vec3f>(j);
      cv::Vec3f* r = rows.ptr<cv::Vec3f>(j);
      for (int x = 0; x < work.cols; ++x) {
        const cv::Vec3f a = n[ax.left[x]], b = n[ax.left[x] + 1];
        r[x] = a + ax.weight[x] * (b - a);
      }
    }
    for (int y = 0; y < work.rows; ++y) {
      const float* a = rows.ptr<float>(ay.left[y]);
      const float* b = rows.ptr<float>(ay.left[y] + 1);
      const float t = ay.weight[y];
      float* o = out.ptr<float>(y);
      for (int k = 0; k < 3 * work.cols; ++k) o[k] = a[k] + t * (b[k] - a[k]);
    }
    return out;
  };
  return {expand(node_mean), expand(node_moment)};
}

}  // namespace

Expected<cv::Mat> SegmentBoxFilterPeer(const cv::Mat& image, const SegmentationOptions& raw) {
  if (auto ok = Validate(raw); !ok) return tl::unexpected(ok.error());
  auto resolved = ResolveProfile(raw);
  if (!resolved) return tl::unexpected(resolved.error());
  const SegmentationOptions& o = *resolved;
  if (o.network) return MakeError(ErrorCode::kUnsupported, "the peer has no learned profile");
  auto input = PrepareInput(image);
  if (!input) return input;
  cv::Mat work = *input;
  if (o.downsample > 1) {
    cv::resize(*input, work, WorkingSize(input->size(), o), 0, 0, cv::INTER_AREA);
  }
  auto patch = ReferencePatch(work.size(), o);
  if (!patch) return tl::unexpected(patch.error());

  // Steps 1-3: window statistics on the grid, contrast image, filter f = 1 - mean moment.
  const PixelStatistics stats = StrideGridStatistics(work, o);
  cv::Mat pixels;
  work.convertTo(pixels, CV_32FC3);
  const cv::Mat contrast = stats.mean + (pixels - stats.mean).mul(stats.moment);
  cv::Mat moment_sum;
  cv::transform(stats.moment, moment_sum, cv::Matx13f(1.0f, 1.0f, 1.0f));
  const cv::Mat f = (3.0f - moment_sum) * (1.0f / 3.0f);

  // Step 4: HLS (float: H in degrees, L and S in [0, 1]).
  cv::Mat hls;
  cv::cvtColor(contrast * (1.0f / 255.0f), hls, cv::COLOR_BGR2HLS);
  std::vector<cv::Mat> hls_c;
  cv::split(hls, hls_c);
  const cv::Mat& hue = hls_c[0];
  const cv::Mat& light = hls_c[1];
  const cv::Mat& sat = hls_c[2];

  // Step 5: reference lightness and the circular mean hue of the patch's saturated pixels.
  const double l_ref = cv::mean(light(*patch))[0];
  double sum_cos = 0.0, sum_sin = 0.0;
  int n_saturated = 0;
  for (int y = patch->y; y < patch->y + patch->height; ++y) {
    for (int x = patch->x; x < patch->x + patch->width; ++x) {
      if (sat.at<float>(y, x) < o.min_saturation) continue;
      const double radians = hue.at<float>(y, x) * CV_PI / 180.0;
      sum_cos += std::cos(radians);
      sum_sin += std::sin(radians);
      ++n_saturated;
    }
  }
  const bool use_hue = n_saturated > 0;
  double h_ref = use_hue ? std::atan2(sum_sin, sum_cos) * 180.0 / CV_PI : 0.0;
  if (h_ref < 0.0) h_ref += 360.0;
  const double a_h = use_hue ? o.a_hue_deg : 360.0;
  const double b_h = use_hue ? o.b_hue_deg : 0.0;

  // Steps 6-7: thresholds and comparisons.
  const cv::Mat t_l = o.a_lightness + o.b_lightness * f;
  const cv::Mat t_h = a_h + b_h * f;
  const float l0 = static_cast<float>(l_ref);
  const cv::Mat below = (l0 - light) < t_l * o.shadow_tolerance;
  const cv::Mat above = (light - l0) < t_l * o.reflection_tolerance;
  cv::Mat hue_diff = cv::abs(hue - static_cast<float>(h_ref));
  hue_diff = cv::min(hue_diff, 360.0f - hue_diff);
  const cv::Mat hue_ok = (sat < o.min_saturation) | (hue_diff < t_h);
  const cv::Mat edge = f < static_cast<float>(1.0 - o.edge_moment);
  cv::Mat mask = below & above & hue_ok & ~edge;
  cv::Mat bins;
  ColourModelBuffers buffers;
  if (o.colour_model) {
    const double k = o.model_floor_filter_scale;
    const cv::Mat loose_l = t_l * k;
    const cv::Mat loose = ((l0 - light) < loose_l * o.shadow_tolerance) &
                          ((light - l0) < loose_l * o.reflection_tolerance) &
                          ((sat < o.min_saturation) | (hue_diff < t_h * k));
    mask.setTo(kCodeNot, ~mask & ~edge);
    mask.setTo(kCodeLoose, loose & (mask == kCodeNot));
    bins.create(work.size(), CV_16UC1);
    for (int y = 0; y < work.rows; ++y) {
      const cv::Vec3f* c = contrast.ptr<cv::Vec3f>(y);
      std::uint16_t* bin = bins.ptr<std::uint16_t>(y);
      for (int x = 0; x < work.cols; ++x)
        bin[x] = ColourBin(c[x][0], c[x][1], c[x][2], o.model_bins);
    }
    ClassifyWithColourModel(bins, o, mask, buffers);
  }

  // Step 8 and the profile's stages.
  cv::Mat scratch;
  const FloorColour floor_colour{&bins, buffers.lut.data()};
  PostProcess(mask, *patch, o, scratch, o.colour_model ? &floor_colour : nullptr);
  if (mask.size() != input->size()) {
    cv::Mat full;
    cv::resize(mask, full, input->size(), 0, 0, cv::INTER_NEAREST);
    return full;
  }
  return mask;
}

}  // namespace floornav::vision::internal
