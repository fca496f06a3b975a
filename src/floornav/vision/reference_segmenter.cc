// The reference implementation: the equations of DESIGN §2 written the straightforward
// OpenCV way, every quantity at every pixel (no stride grid), doubles for the moments.
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "floornav/vision/floor_segmenter.h"
#include "floornav/vision/internal/learned_segmenter.h"
#include "floornav/vision/internal/stages.h"

namespace floornav::vision {

Expected<cv::Mat> SegmentReference(const cv::Mat& image, const SegmentationOptions& raw) {
  if (auto ok = Validate(raw); !ok) return tl::unexpected(ok.error());
  auto resolved = ResolveProfile(raw);
  if (!resolved) return tl::unexpected(resolved.error());
  const SegmentationOptions& o = *resolved;
  if (o.network) return internal::LearnedSegmenter(o).Segment(image, nullptr);
  auto input = internal::PrepareInput(image);
  if (!input) return input;
  cv::Mat work = *input;
  if (o.downsample > 1) {
    cv::resize(*input, work, internal::WorkingSize(input->size(), o), 0, 0, cv::INTER_AREA);
  }
  auto patch = internal::ReferencePatch(work.size(), o);
  if (!patch) return tl::unexpected(patch.error());

  // Steps 1-2: mean and 4th-order central moment over the window, from raw moments.
  cv::Mat i1;
  work.convertTo(i1, CV_64FC3);
  const cv::Mat i2 = i1.mul(i1);
  const cv::Mat i3 = i2.mul(i1);
  const cv::Mat i4 = i2.mul(i2);
  const cv::Size window(o.window_px, o.window_px);
  cv::Mat e1, e2, e3, e4;
  cv::boxFilter(i1, e1, -1, window, {-1, -1}, true, cv::BORDER_REFLECT_101);
  cv::boxFilter(i2, e2, -1, window, {-1, -1}, true, cv::BORDER_REFLECT_101);
  cv::boxFilter(i3, e3, -1, window, {-1, -1}, true, cv::BORDER_REFLECT_101);
  cv::boxFilter(i4, e4, -1, window, {-1, -1}, true, cv::BORDER_REFLECT_101);
  const cv::Mat mu2 = e1.mul(e1);
  cv::Mat moment = e4 - 4.0 * e1.mul(e3) + 6.0 * mu2.mul(e2) - 3.0 * mu2.mul(mu2);
  moment = cv::max(moment, 0.0);
  std::vector<cv::Mat> m_c;
  cv::split(moment, m_c);
  for (auto& m : m_c) {
    double max_m = 0.0;
    cv::minMaxLoc(m, nullptr, &max_m);
    m = max_m > 0.0 ? m / max_m : cv::Mat::zeros(m.size(), m.type());
  }
  cv::Mat mn;
  cv::merge(m_c, mn);

  // Step 3: contrast image; step 4: HLS (float: H in degrees, L and S in [0, 1]).
  const cv::Mat contrast = e1 + (i1 - e1).mul(mn);
  cv::Mat contrast32, hls;
  contrast.convertTo(contrast32, CV_32FC3, 1.0 / 255.0);
  cv::cvtColor(contrast32, hls, cv::COLOR_BGR2HLS);
  std::vector<cv::Mat> hls_c;
  cv::split(hls, hls_c);
  const cv::Mat& hue = hls_c[0];
  const cv::Mat& light = hls_c[1];
  const cv::Mat& sat = hls_c[2];

  // Step 5: reference values in the patch: mean lightness, circular mean of the hue of its
  // saturated pixels (hue is meaningless below min_saturation; none saturated: no hue test).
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

  // Steps 6-7: filter f, thresholds, comparisons.
  cv::Mat mn_sum;
  cv::transform(mn, mn_sum, cv::Matx13d(1.0, 1.0, 1.0));
  cv::Mat f = (3.0 - mn_sum) / 3.0;
  cv::Mat f32;
  f.convertTo(f32, CV_32F);
  const cv::Mat t_l = o.a_lightness + o.b_lightness * f32;
  const cv::Mat t_h = a_h + b_h * f32;
  const cv::Mat below = (static_cast<float>(l_ref) - light) < t_l * o.shadow_tolerance;
  const cv::Mat above = (light - static_cast<float>(l_ref)) < t_l * o.reflection_tolerance;
  cv::Mat hue_diff = cv::abs(hue - static_cast<float>(h_ref));
  hue_diff = cv::min(hue_diff, 360.0f - hue_diff);
  const cv::Mat hue_ok = (sat < o.min_saturation) | (hue_diff < t_h);
  const cv::Mat edge = f32 < static_cast<float>(1.0 - o.edge_moment);
  cv::Mat mask = below & above & hue_ok & ~edge;
  cv::Mat bins;
  internal::ColourModelBuffers buffers;
  if (o.colour_model) {
    // The classification codes the colour model reads (kCode*).
    const double k = o.model_floor_filter_scale;
    const cv::Mat loose_l = t_l * k;
    const cv::Mat loose = ((static_cast<float>(l_ref) - light) < loose_l * o.shadow_tolerance) &
                          ((light - static_cast<float>(l_ref)) < loose_l * o.reflection_tolerance) &
                          ((sat < o.min_saturation) | (hue_diff < t_h * k));
    mask.setTo(internal::kCodeNot, ~mask & ~edge);
    mask.setTo(internal::kCodeLoose, loose & (mask == internal::kCodeNot));
    bins.create(work.size(), CV_16UC1);
    for (int y = 0; y < work.rows; ++y) {
      for (int x = 0; x < work.cols; ++x) {
        const cv::Vec3d c = contrast.at<cv::Vec3d>(y, x);
        bins.at<std::uint16_t>(y, x) =
            internal::ColourBin(static_cast<float>(c[0]), static_cast<float>(c[1]),
                                static_cast<float>(c[2]), o.model_bins);
      }
    }
    internal::ClassifyWithColourModel(bins, o, mask, buffers);
  }

  // Step 8 and the profile's stages.
  cv::Mat scratch;
  const internal::FloorColour floor_colour{&bins, buffers.lut.data()};
  internal::PostProcess(mask, *patch, o, scratch, o.colour_model ? &floor_colour : nullptr);
  if (mask.size() != input->size()) {
    cv::Mat full;
    cv::resize(mask, full, input->size(), 0, 0, cv::INTER_NEAREST);
    return full;
  }
  return mask;
}

}  // namespace floornav::vision
