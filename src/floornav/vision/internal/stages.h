// Pieces shared by the fast and the reference segmenters (vision/*.cc only).
#pragma once

#include <algorithm>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/vision/floor_segmenter.h"

// Hot loops get an AVX2 clone next to the baseline x86-64 code, picked at load time (GCC
// function multiversioning). Only AVX2 integer/float ops, no FMA: the clones compute the same
// bits as the baseline. Off under the sanitizers (ifunc resolvers run before their runtime).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define FLOORNAV_VISION_SIMD __attribute__((target_clones("avx2", "default")))
#else
#define FLOORNAV_VISION_SIMD
#endif

namespace floornav::vision::internal {

// Converts any accepted input to CV_8UC3 BGR (shares data when already BGR) or fails.
Expected<cv::Mat> PrepareInput(const cv::Mat& image);

// Checks that an image of `size` (working resolution) can be segmented with `options`:
// window not larger than the image, reference patch not empty. Returns the patch.
Expected<cv::Rect> ReferencePatch(cv::Size size, const SegmentationOptions& options);

// The working size for a frame of `size` (area-averaged by options.downsample).
cv::Size WorkingSize(cv::Size size, const SegmentationOptions& options);

// Reference values of the patch from per-pixel L (0..1) and H (degrees) images, CV_32F.
struct Reference {
  double l_ref = 0.0;
  double h_ref_deg = 0.0;
};

// Hue distance on the circle, degrees in [0, 180].
inline float HueDistanceDeg(float a, float b) {
  float d = a - b;
  d = d < 0.f ? -d : d;
  return d > 180.f ? 360.f - d : d;
}

// The colour model's two strips in an image of `size`: the floor strip (bottom centre) and
// the top strip (full width).
struct ModelStrips {
  cv::Rect floor, top;
};
ModelStrips ModelStripsFor(cv::Size size, const SegmentationOptions& options);

// Codes of the per-pixel classification the colour model reads (in the rows of its strips)
// and, for texture edges, in every row.
inline constexpr std::uint8_t kCodeEdge = 0;     // texture edge (never floor)
inline constexpr std::uint8_t kCodeNot = 64;     // fails the paper's test
inline constexpr std::uint8_t kCodeLoose = 128;  // passes only the floor strip's loose test
inline constexpr std::uint8_t kCodeFloor = 255;  // passes the paper's test

// The colour model: from a CV_16UC1 image of colour-bin indices (ColourBin), builds the
// floor-strip and top-strip histograms and writes 255 where the bin is floor-like, 0
// elsewhere, into `mask` (buffers.lut then holds the bin -> floor table). On entry `mask` holds
// kCode* values: kCodeEdge or not in every row, the paper's classification in the rows of the two
// strips (ModelStripsFor; there, kCodeNot / kCodeLoose / kCodeFloor). `buffers` are reused between
// calls (no allocation for same-sized histograms).
struct ColourModelBuffers {
  std::vector<float> floor_hist, top_hist, tmp;
  std::vector<std::uint8_t> lut;
};
void ClassifyWithColourModel(const cv::Mat& bins, const SegmentationOptions& options, cv::Mat& mask,
                             ColourModelBuffers& buffers);
// Whether the colour model calls a pixel's colour floor, texture edge or not.
struct FloorColour {
  const cv::Mat* bins;        // CV_16UC1 ColourBin indices
  const std::uint8_t* table;  // ColourModelBuffers::lut after ClassifyWithColourModel
  bool At(int y, int x) const { return table[bins->ptr<std::uint16_t>(y)[x]] != 0; }
};
// Bin index of a contrast-image colour (values in [0, 255]) with `bins` levels per channel.
// The histogram has a zero border of one level on each side (so smoothing needs no bounds
// tests): the index is ((qb + 1) * P + qg + 1) * P + qr + 1 with P = bins + 2.
inline std::uint16_t ColourBin(float b, float g, float r, int bins) {
  const float s = static_cast<float>(bins) / 256.0f;
  const int p = bins + 2;
  const int qb = std::min(bins - 1, std::max(0, static_cast<int>(b * s)));
  const int qg = std::min(bins - 1, std::max(0, static_cast<int>(g * s)));
  const int qr = std::min(bins - 1, std::max(0, static_cast<int>(r * s)));
  return static_cast<std::uint16_t>(((qb + 1) * p + qg + 1) * p + qr + 1);
}
// Step 8 and the profile's stages after the per-pixel classification: morphology,
// connectivity to the patch, column scan. `mask` is CV_8UC1 0/255 at working resolution,
// modified in place; `scratch` is a reusable buffer. `floor_colour` (with the colour model,
// or null) lets the column scan climb through floor-coloured texture edges
// (options.column_extend_px).
void PostProcess(cv::Mat& mask, const cv::Rect& patch, const SegmentationOptions& options,
                 cv::Mat& scratch, const FloorColour* floor_colour = nullptr);

}  // namespace floornav::vision::internal
