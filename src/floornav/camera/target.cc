#include "floornav/camera/target.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace floornav::camera {

Expected<void> Validate(const TargetDescription& target) {
  if (!(std::isfinite(target.side_m) && target.side_m > 0)) {
    return MakeError(ErrorCode::kInvalidArgument, "target size must be positive, got {}",
                     target.side_m);
  }
  if (target.kind == TargetDescription::Kind::kChessboard && (target.cols < 2 || target.rows < 2)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "a chessboard needs at least 2x2 inner corners, got {}x{}", target.cols,
                     target.rows);
  }
  return {};
}

std::string Describe(const TargetDescription& target) {
  if (target.kind == TargetDescription::Kind::kSquare) {
    return fmt::format("white square, side {:.3f} m", target.side_m);
  }
  return fmt::format("chessboard {}x{} inner corners, squares {:.4g} m", target.cols, target.rows,
                     target.side_m);
}

std::vector<Point2> ModelPoints(const TargetDescription& target) {
  const double s = target.side_m;
  if (target.kind == TargetDescription::Kind::kSquare) return {{0, 0}, {s, 0}, {s, s}, {0, s}};
  std::vector<Point2> points;
  for (int j = 0; j < target.rows; ++j) {
    for (int i = 0; i < target.cols; ++i) points.push_back({i * s, j * s});
  }
  return points;
}

std::vector<std::pair<int, int>> KnownSegments(const TargetDescription& target) {
  if (target.kind == TargetDescription::Kind::kSquare) {
    return {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}, {1, 3}};
  }
  std::vector<std::pair<int, int>> segments;
  const int c = target.cols;
  for (int j = 0; j < target.rows; ++j) {
    for (int i = 0; i < c; ++i) {
      const int k = j * c + i;
      if (i + 1 < c) segments.push_back({k, k + 1});
      if (j + 1 < target.rows) segments.push_back({k, k + c});
      if (i + 1 < c && j + 1 < target.rows) {
        segments.push_back({k, k + c + 1});
        segments.push_back({k + 1, k + c});
      }
    }
  }
  return segments;
}

std::vector<std::vector<int>> Symmetries(const TargetDescription& target) {
  if (target.kind == TargetDescription::Kind::kSquare) {
    return {{0, 1, 2, 3}, {1, 2, 3, 0}, {2, 3, 0, 1}, {3, 0, 1, 2}};
  }
  const int c = target.cols, r = target.rows, n = c * r;
  std::vector<std::vector<int>> out;
  std::vector<int> identity(n), turned(n);
  for (int k = 0; k < n; ++k) {
    identity[k] = k;
    turned[k] = n - 1 - k;
  }
  out.push_back(identity);
  out.push_back(turned);
  if (c == r) {
    // Quarter turns: (i, j) -> (j, c - 1 - i) and its inverse.
    std::vector<int> q1(n), q3(n);
    for (int j = 0; j < r; ++j) {
      for (int i = 0; i < c; ++i) {
        q1[j * c + i] = (c - 1 - i) * c + j;
        q3[j * c + i] = i * c + (c - 1 - j);
      }
    }
    out.push_back(q1);
    out.push_back(q3);
  }
  return out;
}

Expected<std::vector<Point2>> DetectChessboard(const cv::Mat& image, int cols, int rows) {
  if (image.empty()) return MakeError(ErrorCode::kInvalidArgument, "empty image");
  if (cols < 2 || rows < 2) {
    return MakeError(ErrorCode::kInvalidArgument, "board needs at least 2x2 inner corners");
  }
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = image;
  }
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(cols, rows);
  bool found = cv::findChessboardCorners(
      gray, pattern, corners,
      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  if (!found) {
    found = cv::findChessboardCorners(gray, pattern, corners,
                                      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  }
  if (!found) {
    return MakeError(ErrorCode::kIllPosed,
                     "no {}x{} chessboard (inner corners) found: check the board size and that "
                     "the whole board is in view",
                     cols, rows);
  }
  // Window about a third of the smallest corner spacing, at least 3 px.
  double min_spacing = 1e9;
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i + 1 < cols; ++i) {
      const auto d = corners[j * cols + i + 1] - corners[j * cols + i];
      min_spacing = std::min<double>(min_spacing, std::hypot(d.x, d.y));
    }
  }
  const int win = std::clamp(static_cast<int>(min_spacing / 3), 3, 11);
  cv::cornerSubPix(gray, corners, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  std::vector<Point2> points;
  for (const auto& c : corners) points.push_back({c.x, c.y});
  // Right-handed floor frame: the model is counter-clockwise on the floor, which the camera
  // shows with a negative shoelace area (v down). Reverse each row when it is the other way.
  const Point2 a = points[0], b = points[cols - 1], c = points[(rows - 1) * cols + cols - 1];
  if (Cross(b - a, c - b) > 0) {
    for (int j = 0; j < rows; ++j) {
      std::reverse(points.begin() + j * cols, points.begin() + (j + 1) * cols);
    }
  }
  return points;
}

Expected<std::pair<int, int>> ParseBoardSize(const std::string& text) {
  int cols = 0, rows = 0;
  char x = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &cols, &x, &rows, &extra) != 3 ||
      (x != 'x' && x != 'X') || cols < 2 || rows < 2 || cols > 100 || rows > 100) {
    return MakeError(ErrorCode::kUsage,
                     "board size must be COLSxROWS inner corners (e.g. 9x6), got '{}'", text);
  }
  return std::make_pair(cols, rows);
}

}  // namespace floornav::camera
