// Detection of the paper's calibration target: a white square lying on a darker floor.
//
// The detector thresholds the image (several thresholds: Otsu and local adaptive, so uneven
// light and textured floors do not hide the square), keeps the largest convex bright
// quadrilateral, then refines each vertex to sub-pixel accuracy by sampling the four edges
// along their normals, fitting a line to each edge (total least squares) and intersecting
// adjacent lines.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::camera {

struct SquareDetectorOptions {
  // Candidate regions smaller than this fraction of the image area are ignored.
  double min_area_fraction = 0.0005;
  // Minimum margin (px) between the square and the image border.
  double border_margin_px = 3.0;
  // A second candidate at least this fraction of the best one's area makes the image ambiguous.
  double second_candidate_ratio = 0.3;
  // Minimum contrast (grey levels) between the inside of the square and the floor around it.
  double min_contrast = 25.0;
  // Half length (px) of the intensity profile sampled across each edge.
  double edge_search_px = 4.0;
  // Number of edge refinement rounds (0 keeps the contour's pixel-level vertices).
  int refinement_rounds = 2;
};

template <class V>
void VisitFields(SquareDetectorOptions& o, V& v) {
  v("min_area_fraction", o.min_area_fraction);
  v("border_margin_px", o.border_margin_px);
  v("second_candidate_ratio", o.second_candidate_ratio);
  v("min_contrast", o.min_contrast);
  v("edge_search_px", o.edge_search_px);
  v("refinement_rounds", o.refinement_rounds);
}
Expected<void> Validate(const SquareDetectorOptions& o);

struct SquareDetection {
  // Sub-pixel vertices (u right, v down). Vertex 0 is the one nearest the bottom-right image
  // corner; the order runs counter-clockwise as seen on screen (bottom-right, top-right,
  // top-left, bottom-left for a square straight ahead), i.e. counter-clockwise on the floor
  // seen from above, so edge 0->1 points away from the camera and edge 0->3 to the left.
  std::array<Point2, 4> vertices_px;
  double area_px = 0.0;
  double contrast = 0.0;  // mean grey level inside minus mean of the floor ring around it
  // RMS distance (px) of the sampled edge points to their fitted lines.
  double edge_fit_rms_px = 0.0;
};

// Finds the one white square in an 8-bit BGR or grey image. Errors (kIllPosed, with a reason
// a user can act on): nothing square-like, the square cut by the image border, two candidate
// squares; kInvalidArgument for an empty image.
Expected<SquareDetection> DetectSquare(const cv::Mat& image,
                                       const SquareDetectorOptions& options = {});

// Draws the detection (edges, numbered vertices) on a copy of the image, for reports and docs.
cv::Mat DrawSquareDetection(const cv::Mat& image, const SquareDetection& detection);

}  // namespace floornav::camera
