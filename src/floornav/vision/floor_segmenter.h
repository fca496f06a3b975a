// Floor segmentation (paper §3, DESIGN §2): every camera frame becomes a binary image,
// 255 = floor (free), 0 = not floor (obstacle, wall, anything else).
//
// The `paper` profile is the paper's statistical method, step by step:
//   1. per channel c, local mean mu_c and 4th-order central moment m_c over a w x w window,
//      computed on a grid of stride k and interpolated bilinearly in between;
//   2. normalised moment mn_c = m_c / max(m_c) over the image;
//   3. contrast image new_c = mu_c + (I_c - mu_c) * mn_c            (eq. 10);
//   4. HSL of `new` (H in degrees, S and L in [0, 1]);
//   5. reference patch at the bottom centre: circular mean hue H_ref, mean lightness L_ref;
//   6. f = (3 - sum_c mn_c) / 3                                     (eq. 11);
//   7. floor where |L - L_ref| < a_L + b_L f and hue distance < a_H + b_H f
//      (hue counts as matching where the saturation is below `min_saturation`);
//   8. morphological opening and closing; 255 floor, 0 not floor.
// Other profiles add measured improvements (see ProfileNames() and docs/vision.md).
// The `learned` profile replaces steps 1-8 by a small encoder-decoder network (trained by
// train/floor_segmenter, shipped in vision/models/) run by OpenCV's DNN module: the frame is
// resized to the network input, the floor logits are scaled back to the frame and thresholded.
//
// FloorSegmenter is the fast implementation (box sums on the stride grid, one fused
// per-pixel pass, reusable buffers); SegmentReference is the straightforward OpenCV version
// of the same equations at every pixel, the oracle of the tests and the benchmark's peer.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "floornav/core/error.h"

namespace floornav::vision {

struct SegmentationOptions {
  // "paper", "default" or another name from ProfileNames(). A named profile fixes the
  // pipeline switches marked [profile] below; "custom" takes them from this struct.
  // Numeric parameters apply to every profile.
  std::string profile = "default";

  // Steps 1-3: window side w (odd, >= 3) and grid stride k (>= 1), in working pixels.
  int window_px = 7;
  int stride_px = 4;
  // [profile] Working resolution: the frame is area-averaged by this integer factor before
  // segmenting and the mask is scaled back (1 = full resolution).
  int downsample = 1;

  // Step 5: the reference floor patch, as fractions of the image size: centred at
  // `patch_center_x_frac`, its bottom edge `patch_bottom_frac` above the image bottom.
  double patch_width_frac = 0.2;
  double patch_height_frac = 0.1;
  double patch_center_x_frac = 0.5;
  double patch_bottom_frac = 0.0;

  // Step 7: thresholds T_L = a_L + b_L f (lightness, [0, 1] units) and T_H = a_H + b_H f
  // (hue, degrees). Hue matches anywhere the HSL saturation is below min_saturation.
  double a_lightness = 0.08;
  double b_lightness = 0.05;
  double a_hue_deg = 15.0;
  double b_hue_deg = 0.0;
  double min_saturation = 0.1;

  // Step 8: morphology, square structuring elements (0 = skip): opening removes isolated
  // floor specks, closing fills small holes. Side in working pixels.
  int open_px = 3;
  int close_px = 5;

  // [profile] Improvements beyond the paper (each measured in docs/vision.md):
  // keep only floor 8-connected to the reference patch;
  bool connect_to_reference = false;
  // per column, floor is the run from the bottom up to the first non-floor gap taller than
  // column_gap_frac of the image height (0 = off);
  double column_gap_frac = 0.0;
  // with the column scan, the floor's top edge is median-filtered across columns over this
  // fraction of the image width (removes spikes that climb walls of the floor's colour);
  double column_smooth_frac = 0.0;
  // that median adds at most this fraction of the image height of floor to a column: a narrow
  // obstacle whose columns end far below their neighbours' (a table leg near the robot) stays,
  // shallow notches along a wall's base are still filled (1 = the plain median, which paints a
  // leg narrower than half the window as floor);
  double column_smooth_max_fill_frac = 0.3;
  // with the column scan and the colour model, each column's floor top then climbs up to
  // this many working pixels through floor-coloured pixels the texture-edge test vetoed (its
  // window blurs the floor's border by about half a window; 0 = off);
  int column_extend_px = 0;
  // lightness threshold below L_ref multiplied by this factor (shadows), above it by
  // reflection_tolerance (reflections); 1 and 1 = the paper's symmetric test;
  double shadow_tolerance = 1.0;
  double reflection_tolerance = 1.0;
  // temporal reference model: L_ref/H_ref blend with the previous frame's by this weight of
  // the past (0 = every frame on its own). Only FloorSegmenter keeps state; see Reset().
  double temporal_weight = 0.0;
  // colour model instead of the L/H thresholds (after Ulrich & Nourbakhsh 2000): a pixel is
  // floor when its contrast-image colour (model_bins levels per channel) is more than
  // model_ratio times as frequent in the floor strip (bottom model_floor_height_frac of the
  // image, central model_floor_width_frac) as in the top model_top_frac of the image, and
  // its share of the floor strip is at least model_min_share.
  bool colour_model = false;
  double model_floor_height_frac = 0.25;
  double model_floor_width_frac = 0.6;
  double model_top_frac = 0.45;
  double model_ratio = 0.5;
  double model_min_share = 1e-4;
  int model_bins = 32;
  // The floor strip counts only pixels that pass the paper's L/H test with thresholds scaled
  // by model_floor_filter_scale (walls and objects reaching the bottom stay out; 0 = count
  // every pixel); with model_top_filter the top strip counts only pixels that fail the
  // unscaled test (a camera looking down sees floor at the top of the frame too).
  double model_floor_filter_scale = 2.0;
  bool model_top_filter = true;

  // [profile] Texture edges: pixels whose normalised moment (mean over channels, 1 - f) exceeds
  // this are never floor (1 = off, the paper); they stop the connectivity and the column scan.
  double edge_moment = 1.0;

  // [profile] The learned segmenter instead of the statistics (steps 1-8 and the stages above
  // are not used; the reference patch still defines FloorReferenceTopRow).
  bool network = false;
  // The network's ONNX file; empty = the shipped model (DefaultFloorModelPath()).
  std::string model_path = "";
  // The network input the frame is resized to (the model's training size; multiples of 16).
  int network_width_px = 192;
  int network_height_px = 128;
  // Floor where the network's floor probability exceeds this (chosen by block cross-validation
  // inside the tune photos: docs/vision.md, "Training").
  double network_threshold = 0.55;

  // Fill LastDebug() on every Segment call (costs time; for docs and the web page).
  bool keep_debug = false;
  // Worker threads for the per-pixel pass and OpenCV's threads during the network's forward
  // pass (1 = the calling thread only).
  int threads = 1;
};

template <class V>
void VisitFields(SegmentationOptions& o, V& v) {
  v("profile", o.profile);
  v("window_px", o.window_px);
  v("stride_px", o.stride_px);
  v("downsample", o.downsample);
  v("patch_width_frac", o.patch_width_frac);
  v("patch_height_frac", o.patch_height_frac);
  v("patch_center_x_frac", o.patch_center_x_frac);
  v("patch_bottom_frac", o.patch_bottom_frac);
  v("a_lightness", o.a_lightness);
  v("b_lightness", o.b_lightness);
  v("a_hue_deg", o.a_hue_deg);
  v("b_hue_deg", o.b_hue_deg);
  v("min_saturation", o.min_saturation);
  v("open_px", o.open_px);
  v("close_px", o.close_px);
  v("connect_to_reference", o.connect_to_reference);
  v("column_gap_frac", o.column_gap_frac);
  v("column_smooth_frac", o.column_smooth_frac);
  v("column_smooth_max_fill_frac", o.column_smooth_max_fill_frac);
  v("column_extend_px", o.column_extend_px);
  v("shadow_tolerance", o.shadow_tolerance);
  v("reflection_tolerance", o.reflection_tolerance);
  v("temporal_weight", o.temporal_weight);
  v("colour_model", o.colour_model);
  v("model_floor_height_frac", o.model_floor_height_frac);
  v("model_floor_width_frac", o.model_floor_width_frac);
  v("model_top_frac", o.model_top_frac);
  v("model_ratio", o.model_ratio);
  v("model_min_share", o.model_min_share);
  v("model_bins", o.model_bins);
  v("model_floor_filter_scale", o.model_floor_filter_scale);
  v("model_top_filter", o.model_top_filter);
  v("edge_moment", o.edge_moment);
  v("network", o.network);
  v("model_path", o.model_path);
  v("network_width_px", o.network_width_px);
  v("network_height_px", o.network_height_px);
  v("network_threshold", o.network_threshold);
  v("keep_debug", o.keep_debug);
  v("threads", o.threads);
}

// Checks ranges (window odd >= 3, stride >= 1, fractions in [0, 1], thresholds >= 0, a known
// profile, ...); kConfig-style message naming the field.
Expected<void> Validate(const SegmentationOptions& options);

// The shipped model of the learned profile: $FLOORNAV_FLOOR_MODEL when set, else
// share/floornav/floor_segmenter.onnx beside the executable's bin/ when present, else the
// source tree's src/floornav/vision/models/floor_segmenter.onnx (compiled in).
std::string DefaultFloorModelPath();

// Every profile name SegmentationOptions::profile accepts ("paper", "default", ...).
std::vector<std::string> ProfileNames();
// The options with the profile's switches applied (profile "custom": unchanged).
// kInvalidArgument for an unknown profile name.
Expected<SegmentationOptions> ResolveProfile(const SegmentationOptions& options);

// The highest image row the segmentation of a `size` frame learns the floor from: the top edge
// of its reference patch or, with the colour model, of the model's floor strip when that is
// higher; in the frame's pixels (working-resolution rows scaled back). `options`: resolved
// (ResolveProfile). kInvalidArgument as Segment for a frame too small for the options.
Expected<double> FloorReferenceTopRow(cv::Size size, const SegmentationOptions& options);

// Intermediate images of the last frame, at the input's size, for docs and the web page.
// The learned profile fills `moment` with the floor probability (0..255), `contrast` with the
// frame, the thresholds with zeros.
struct DebugImages {
  cv::Mat moment;       // CV_8UC1: sum_c mn_c / 3 scaled to 0..255 (bright = texture/edges)
  cv::Mat contrast;     // CV_8UC3: the contrast image `new` of eq. 10 (BGR)
  cv::Mat threshold_l;  // CV_8UC1: T_L scaled by 255
  cv::Mat threshold_h;  // CV_8UC1: T_H in degrees, clamped to 255
  cv::Mat raw_mask;     // CV_8UC1: step 7 before morphology and the profile's stages
  cv::Mat overlay;      // CV_8UC3: the frame with floor tinted green and the patch outlined
  double l_ref = 0.0;   // reference lightness, [0, 1]
  double h_ref_deg = 0.0;
};

// The fast implementation. Buffers are kept between calls, so a stream of same-sized frames
// allocates nothing after the first. Not thread-safe: one segmenter per camera stream.
class FloorSegmenter {
 public:
  // FLOORNAV_CHECKs that Validate(options) passes: validate user input first.
  explicit FloorSegmenter(SegmentationOptions options);
  ~FloorSegmenter();
  FloorSegmenter(FloorSegmenter&&) noexcept;
  FloorSegmenter& operator=(FloorSegmenter&&) noexcept;

  // `bgr`: CV_8UC3 (CV_8UC1 and CV_8UC4 are converted). Returns CV_8UC1 of the same size,
  // 255 floor, 0 not floor. Errors: kInvalidArgument for an empty image, another depth, or
  // an image smaller than the window or whose reference patch is empty; learned profile:
  // kNotFound or kParse naming the model file when it is missing or not a loadable model.
  // The returned Mat owns its data (safe to keep).
  Expected<cv::Mat> Segment(const cv::Mat& bgr);

  // Forgets the temporal reference model (start of a new sequence).
  void Reset();
  // The options in force, profile resolved.
  const SegmentationOptions& options() const;
  // Valid after a successful Segment with keep_debug set; empty images otherwise.
  const DebugImages& LastDebug() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Straightforward OpenCV version of the same profile at every pixel (boxFilter moments,
// cvtColor to HLS, comparisons). Stateless: temporal_weight has no effect. Same contract and
// errors as FloorSegmenter::Segment (plus kInvalidArgument when Validate fails).
Expected<cv::Mat> SegmentReference(const cv::Mat& bgr, const SegmentationOptions& options);

// Floor-class scores of a mask against ground truth (both CV_8UC1, same size, > 127 = floor).
// Empty union gives iou 1; no predicted floor gives precision 1; no true floor gives recall 1.
struct MaskScore {
  double iou = 0.0;
  double precision = 0.0;
  double recall = 0.0;
};
MaskScore ScoreMask(const cv::Mat& mask, const cv::Mat& truth);
// Fraction of pixels where two masks agree (both CV_8UC1, same size, > 127 = floor).
double MaskAgreement(const cv::Mat& a, const cv::Mat& b);

// The frame with floor pixels tinted green and the rest left as is (CV_8UC3, frame's size).
cv::Mat MakeOverlay(const cv::Mat& bgr, const cv::Mat& mask);

}  // namespace floornav::vision
