#include "floornav/camera/square_detector.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

namespace floornav::camera {

Expected<void> Validate(const SquareDetectorOptions& o) {
  if (!(o.min_area_fraction > 0 && o.min_area_fraction < 0.5)) {
    return MakeError(ErrorCode::kConfig, "min_area_fraction must be in (0, 0.5), got {}",
                     o.min_area_fraction);
  }
  if (!(o.border_margin_px >= 0)) {
    return MakeError(ErrorCode::kConfig, "border_margin_px must be >= 0, got {}",
                     o.border_margin_px);
  }
  if (!(o.second_candidate_ratio > 0 && o.second_candidate_ratio <= 1)) {
    return MakeError(ErrorCode::kConfig, "second_candidate_ratio must be in (0, 1], got {}",
                     o.second_candidate_ratio);
  }
  if (!(o.min_contrast > 0)) {
    return MakeError(ErrorCode::kConfig, "min_contrast must be > 0, got {}", o.min_contrast);
  }
  if (!(o.edge_search_px >= 1)) {
    return MakeError(ErrorCode::kConfig, "edge_search_px must be >= 1, got {}", o.edge_search_px);
  }
  if (o.refinement_rounds < 0 || o.refinement_rounds > 10) {
    return MakeError(ErrorCode::kConfig, "refinement_rounds must be in [0, 10], got {}",
                     o.refinement_rounds);
  }
  return {};
}

namespace {

struct Candidate {
  std::array<Point2, 4> quad;
  double area = 0;
  double contrast = 0;
  Point2 centre;
};

double SignedArea(const std::array<Point2, 4>& q) {
  double a = 0;
  for (int i = 0; i < 4; ++i) a += Cross(q[i], q[(i + 1) % 4]);
  return 0.5 * a;
}

// Orders the vertices counter-clockwise on screen (negative shoelace area with v down) and
// starts at the vertex nearest the bottom-right corner (largest u + v).
std::array<Point2, 4> CanonicalOrder(std::array<Point2, 4> q) {
  if (SignedArea(q) > 0) std::swap(q[1], q[3]);
  int start = 0;
  for (int i = 1; i < 4; ++i) {
    if (q[i].x + q[i].y > q[start].x + q[start].y) start = i;
  }
  std::array<Point2, 4> out;
  for (int i = 0; i < 4; ++i) out[i] = q[(start + i) % 4];
  return out;
}

double Sample(const cv::Mat& gray_f, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= gray_f.cols || y0 + 1 >= gray_f.rows) return -1;
  const double ax = x - x0, ay = y - y0;
  const float* r0 = gray_f.ptr<float>(y0);
  const float* r1 = gray_f.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) +
         ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

double MeanInMask(const cv::Mat& gray, const cv::Mat& mask) {
  if (cv::countNonZero(mask) == 0) return 0;
  return cv::mean(gray, mask)[0];
}

// Mean inside the (eroded) quad minus mean in a ring around it.
double Contrast(const cv::Mat& gray, const std::array<Point2, 4>& quad) {
  std::vector<cv::Point> poly;
  for (const auto& p : quad) poly.emplace_back(cvRound(p.x), cvRound(p.y));
  cv::Rect box = cv::boundingRect(poly);
  const int pad = std::max(4, static_cast<int>(0.15 * std::max(box.width, box.height)));
  cv::Rect roi = (box + cv::Size(2 * pad, 2 * pad)) - cv::Point(pad, pad);
  roi &= cv::Rect(0, 0, gray.cols, gray.rows);
  for (auto& p : poly) p -= roi.tl();
  cv::Mat inside(roi.size(), CV_8U, cv::Scalar(0));
  cv::fillConvexPoly(inside, poly, cv::Scalar(255));
  const int k = std::max(1, pad / 3);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * k + 1, 2 * k + 1));
  cv::Mat inner, outer;
  cv::erode(inside, inner, kernel);
  cv::dilate(inside, outer, kernel);
  cv::Mat ring;
  cv::Mat outer2;
  cv::dilate(outer, outer2, kernel, cv::Point(-1, -1), 2);
  cv::bitwise_and(outer2, ~outer, ring);
  const cv::Mat g = gray(roi);
  return MeanInMask(g, inner) - MeanInMask(g, ring);
}

double MinInteriorAngleDeg(const std::array<Point2, 4>& q) {
  double min_angle = 180;
  for (int i = 0; i < 4; ++i) {
    const Point2 a = q[(i + 3) % 4] - q[i], b = q[(i + 1) % 4] - q[i];
    const double na = Norm(a), nb = Norm(b);
    if (na < 1e-9 || nb < 1e-9) return 0;
    min_angle =
        std::min(min_angle, RadToDeg(std::acos(std::clamp(Dot(a, b) / (na * nb), -1.0, 1.0))));
  }
  return min_angle;
}

bool IsConvex(const std::array<Point2, 4>& q) {
  int sign = 0;
  for (int i = 0; i < 4; ++i) {
    const double c = Cross(q[(i + 1) % 4] - q[i], q[(i + 2) % 4] - q[(i + 1) % 4]);
    const int s = c > 0 ? 1 : (c < 0 ? -1 : 0);
    if (s == 0) return false;
    if (sign == 0) sign = s;
    if (s != sign) return false;
  }
  return true;
}

// Reduces a contour to a quadrilateral when it is one; nullopt otherwise.
std::optional<std::array<Point2, 4>> QuadFromContour(const std::vector<cv::Point>& contour) {
  std::vector<cv::Point> hull;
  cv::convexHull(contour, hull);
  const double perimeter = cv::arcLength(hull, true);
  std::vector<cv::Point> approx;
  for (double eps = 0.01; eps <= 0.08; eps += 0.005) {
    cv::approxPolyDP(hull, approx, eps * perimeter, true);
    if (approx.size() <= 4) break;
  }
  if (approx.size() != 4) return std::nullopt;
  std::array<Point2, 4> q;
  for (int i = 0; i < 4; ++i)
    q[i] = {static_cast<double>(approx[i].x), static_cast<double>(approx[i].y)};
  if (!IsConvex(q)) return std::nullopt;
  const double quad_area = std::abs(SignedArea(q));
  const double area = cv::contourArea(contour);
  if (quad_area <= 0 || area / quad_area < 0.85 || area / quad_area > 1.15) return std::nullopt;
  if (MinInteriorAngleDeg(q) < 20) return std::nullopt;
  for (int i = 0; i < 4; ++i) {
    if (Distance(q[i], q[(i + 1) % 4]) < 6) return std::nullopt;
  }
  return q;
}

struct Line {
  Point2 point;
  Point2 direction;  // unit
};

std::optional<Point2> Intersect(const Line& a, const Line& b) {
  const double den = Cross(a.direction, b.direction);
  if (std::abs(den) < 1e-9) return std::nullopt;
  const double t = Cross(b.point - a.point, b.direction) / den;
  return a.point + t * a.direction;
}

// Total least squares line through points; returns the RMS distance too.
std::optional<std::pair<Line, double>> FitLine(const std::vector<Point2>& pts) {
  if (pts.size() < 3) return std::nullopt;
  Point2 mean;
  for (const auto& p : pts) mean += p;
  mean = mean / static_cast<double>(pts.size());
  double sxx = 0, sxy = 0, syy = 0;
  for (const auto& p : pts) {
    const Point2 d = p - mean;
    sxx += d.x * d.x;
    sxy += d.x * d.y;
    syy += d.y * d.y;
  }
  const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
  const Line line{mean, {std::cos(angle), std::sin(angle)}};
  double ss = 0;
  for (const auto& p : pts) {
    const double d = Cross(line.direction, p - mean);
    ss += d * d;
  }
  return std::make_pair(line, std::sqrt(ss / pts.size()));
}

// One refinement round: the square's edges re-measured at sub-pixel level from the grey image.
std::optional<std::pair<std::array<Point2, 4>, double>> RefineQuad(
    const cv::Mat& gray_f, const std::array<Point2, 4>& quad, double search_px,
    double min_contrast) {
  // Screen orientation: for negative shoelace area the outward normal of edge d is (d.y, -d.x)
  // rotated accordingly; compute it from the centre instead to be independent of the order.
  Point2 centre;
  for (const auto& p : quad) centre += p;
  centre = centre / 4.0;
  std::array<Line, 4> lines;
  double total_ss = 0;
  int total_n = 0;
  for (int e = 0; e < 4; ++e) {
    const Point2 a = quad[e], b = quad[(e + 1) % 4];
    const double len = Distance(a, b);
    const Point2 d = (b - a) / len;
    Point2 n{-d.y, d.x};
    if (Dot(n, 0.5 * (a + b) - centre) < 0) n = -n;
    const double r = std::max(search_px, 0.0);
    // Keep the profiles clear of the adjacent edges: near an acute corner the other edge is
    // within the profile's reach (distance t * sin(angle) at t along this edge).
    auto corner_clearance = [&](Point2 corner, Point2 other) {
      const Point2 o = other - corner;
      const double sin_angle = std::abs(Cross(d, o)) / std::max(Norm(o), 1e-9);
      return (r + 1.5) / std::max(sin_angle, 0.05);
    };
    double t0 = corner_clearance(a, quad[(e + 3) % 4]) / len;
    double t1 = 1.0 - corner_clearance(b, quad[(e + 2) % 4]) / len;
    t0 = std::max(t0, 0.08);
    t1 = std::min(t1, 0.92);
    if (t1 - t0 < 0.2) {  // a short edge between acute corners: best effort around its middle
      t0 = 0.3;
      t1 = 0.7;
    }
    const int samples = std::clamp(static_cast<int>((t1 - t0) * len / 0.5), 6, 400);
    const double step = 0.25;
    const int m = static_cast<int>(2 * r / step) + 1;
    std::vector<double> profile(m);
    std::vector<Point2> pts;
    for (int i = 0; i < samples; ++i) {
      const double t = t0 + (t1 - t0) * (i + 0.5) / samples;
      const Point2 p = a + (t * len) * d;
      bool ok = true;
      for (int k = 0; k < m && ok; ++k) {
        const Point2 q = p + (-r + k * step) * n;
        profile[k] = Sample(gray_f, q.x, q.y);
        if (profile[k] < 0) ok = false;
      }
      if (!ok) continue;
      const int tail = std::max(2, m / 6);
      double inside = 0, outside = 0;
      for (int k = 0; k < tail; ++k) {
        inside += profile[k];
        outside += profile[m - 1 - k];
      }
      inside /= tail;
      outside /= tail;
      if (inside - outside < 0.5 * min_contrast) continue;
      const double mid = 0.5 * (inside + outside);
      // The crossing of the mid level nearest the profile centre.
      double best = 1e9;
      for (int k = 0; k + 1 < m; ++k) {
        if (profile[k] >= mid && profile[k + 1] < mid) {
          const double f = (profile[k] - mid) / (profile[k] - profile[k + 1]);
          const double offset = -r + (k + f) * step;
          if (std::abs(offset) < std::abs(best)) best = offset;
        }
      }
      if (best > 1e8) continue;
      pts.push_back(p + best * n);
    }
    auto fit = FitLine(pts);
    if (!fit) return std::nullopt;
    // One pass of outlier rejection (dirt on the square, a floor texture touching the edge).
    const double limit = std::max(3.0 * fit->second, 0.3);
    std::vector<Point2> kept;
    for (const auto& p : pts) {
      if (std::abs(Cross(fit->first.direction, p - fit->first.point)) <= limit) kept.push_back(p);
    }
    if (kept.size() != pts.size()) {
      auto refit = FitLine(kept);
      if (!refit) return std::nullopt;
      fit = refit;
    }
    lines[e] = fit->first;
    total_ss += fit->second * fit->second * kept.size();
    total_n += static_cast<int>(kept.size());
  }
  std::array<Point2, 4> out;
  for (int i = 0; i < 4; ++i) {
    auto v = Intersect(lines[(i + 3) % 4], lines[i]);
    if (!v || Distance(*v, quad[i]) > 3 * search_px + 3) return std::nullopt;
    out[i] = *v;
  }
  return std::make_pair(out, std::sqrt(total_ss / std::max(1, total_n)));
}

}  // namespace

Expected<SquareDetection> DetectSquare(const cv::Mat& image, const SquareDetectorOptions& options) {
  if (image.empty()) return MakeError(ErrorCode::kInvalidArgument, "empty image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    return MakeError(ErrorCode::kInvalidArgument, "expected an 8-bit grey or BGR image");
  }
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = image;
  }
  cv::Mat blurred;
  cv::GaussianBlur(gray, blurred, cv::Size(5, 5), 0);
  const double image_area = static_cast<double>(gray.cols) * gray.rows;
  const double min_area = options.min_area_fraction * image_area;

  // Threshold candidates: global Otsu and local adaptive (uneven light).
  std::vector<cv::Mat> masks;
  {
    cv::Mat otsu;
    cv::threshold(blurred, otsu, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    masks.push_back(otsu);
    int block = std::max(31, std::min(gray.cols, gray.rows) / 3) | 1;
    cv::Mat adaptive;
    cv::adaptiveThreshold(blurred, adaptive, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY,
                          block, -options.min_contrast * 0.5);
    masks.push_back(adaptive);
  }
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  std::vector<Candidate> candidates;
  bool border_blob = false;
  double border_blob_area = 0;
  int regions = 0;
  const double m = options.border_margin_px;
  for (auto& mask : masks) {
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kernel);
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, kernel, cv::Point(-1, -1), 2);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    for (const auto& contour : contours) {
      const double area = cv::contourArea(contour);
      if (area < min_area) continue;
      // A region covering most of the image is background (a bright floor), not the target.
      if (area > 0.6 * image_area) continue;
      ++regions;
      const cv::Rect box = cv::boundingRect(contour);
      const bool touches = box.x <= m || box.y <= m || box.x + box.width >= gray.cols - m ||
                           box.y + box.height >= gray.rows - m;
      if (touches) {
        // Partial square: its hull, clipped by the border, is still compact and convex-ish.
        std::vector<cv::Point> hull;
        cv::convexHull(contour, hull);
        const double fill = area / std::max(1.0, cv::contourArea(hull));
        if (fill > 0.85 && area >= 3 * min_area) {
          border_blob = true;
          border_blob_area = std::max(border_blob_area, area);
        }
        continue;
      }
      auto quad = QuadFromContour(contour);
      if (!quad) continue;
      const double contrast = Contrast(gray, *quad);
      if (contrast < options.min_contrast) continue;
      Candidate c;
      c.quad = CanonicalOrder(*quad);
      c.area = std::abs(SignedArea(c.quad));
      c.contrast = contrast;
      for (const auto& p : c.quad) c.centre += p / 4.0;
      candidates.push_back(c);
    }
  }
  // The same square found by several thresholds counts once; keep the version with the best
  // contrast (a threshold that merged the square with a bright patch of floor has less).
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.contrast > b.contrast; });
  std::vector<Candidate> unique;
  for (const auto& c : candidates) {
    bool duplicate = false;
    for (const auto& u : unique) {
      if (Distance(c.centre, u.centre) < 0.25 * std::sqrt(std::max(u.area, c.area))) {
        duplicate = true;
      }
    }
    if (!duplicate) unique.push_back(c);
  }
  std::sort(unique.begin(), unique.end(),
            [](const Candidate& a, const Candidate& b) { return a.area > b.area; });
  if (unique.empty()) {
    if (border_blob) {
      return MakeError(ErrorCode::kIllPosed,
                       "the square is cut by the image border (a bright region of {:.0f} px "
                       "touches it): move the square fully into view",
                       border_blob_area);
    }
    return MakeError(ErrorCode::kIllPosed,
                     "nothing square-like found ({} bright regions examined): is the white "
                     "square on the floor and in view?",
                     regions);
  }
  if (unique.size() > 1 && unique[1].area >= options.second_candidate_ratio * unique[0].area) {
    return MakeError(ErrorCode::kIllPosed,
                     "two candidate squares, at pixels ({:.0f}, {:.0f}) and ({:.0f}, {:.0f}): "
                     "leave only one white square in view",
                     unique[0].centre.x, unique[0].centre.y, unique[1].centre.x,
                     unique[1].centre.y);
  }
  const Candidate& best = unique[0];

  SquareDetection detection;
  detection.vertices_px = best.quad;
  detection.contrast = best.contrast;
  cv::Mat gray_f;
  gray.convertTo(gray_f, CV_32F);
  cv::GaussianBlur(gray_f, gray_f, cv::Size(0, 0), 0.8);
  const double side = std::sqrt(best.area);
  const double search = std::max(options.edge_search_px, 0.03 * side);
  for (int round = 0; round < options.refinement_rounds; ++round) {
    // The first round starts from pixel-level vertices; later ones from sub-pixel ones, so
    // shorter profiles suffice and stay clear of the corners.
    const double r = round == 0 ? search : std::min(search, 2.5);
    auto refined = RefineQuad(gray_f, detection.vertices_px, r, options.min_contrast);
    // Shorter profiles stay clear of the neighbouring edges of small or acute squares.
    for (double shorter : {2.5, 1.5}) {
      if (refined || shorter >= r) continue;
      refined = RefineQuad(gray_f, detection.vertices_px, shorter, options.min_contrast);
    }
    if (!refined) {
      if (round == 0) {
        return MakeError(ErrorCode::kIllPosed,
                         "the square's edges could not be measured (too blurred or too little "
                         "contrast: {:.0f} grey levels)",
                         best.contrast);
      }
      break;
    }
    detection.vertices_px = refined->first;
    detection.edge_fit_rms_px = refined->second;
  }
  for (const auto& p : detection.vertices_px) {
    if (p.x < m || p.y < m || p.x > gray.cols - 1 - m || p.y > gray.rows - 1 - m) {
      return MakeError(ErrorCode::kIllPosed,
                       "the square is cut by the image border (vertex at ({:.1f}, {:.1f}))", p.x,
                       p.y);
    }
  }
  detection.area_px = std::abs(SignedArea(detection.vertices_px));
  return detection;
}

cv::Mat DrawSquareDetection(const cv::Mat& image, const SquareDetection& detection) {
  cv::Mat out;
  if (image.channels() == 1) {
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  } else {
    out = image.clone();
  }
  constexpr int kShift = 4;
  auto P = [](Point2 p) { return cv::Point(cvRound(p.x * 16), cvRound(p.y * 16)); };
  const int thickness = std::max(1, out.cols / 400);
  for (int i = 0; i < 4; ++i) {
    cv::line(out, P(detection.vertices_px[i]), P(detection.vertices_px[(i + 1) % 4]),
             cv::Scalar(0, 200, 0), thickness, cv::LINE_AA, kShift);
  }
  for (int i = 0; i < 4; ++i) {
    const Point2 p = detection.vertices_px[i];
    cv::circle(out, P(p), 4 * 16, cv::Scalar(0, 0, 255), thickness, cv::LINE_AA, kShift);
    cv::putText(out, std::to_string(i), cv::Point(cvRound(p.x) + 6, cvRound(p.y) - 6),
                cv::FONT_HERSHEY_SIMPLEX, 0.5 + out.cols / 1600.0, cv::Scalar(0, 0, 255), thickness,
                cv::LINE_AA);
  }
  return out;
}

}  // namespace floornav::camera
