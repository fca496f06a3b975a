// Calibration targets: the paper's white square (side s) and, beyond the paper, a chessboard
// (COLS x ROWS inner corners, square size S). Both give points with known relative positions on
// the floor; the target frame has its origin at point 0 and x along the first edge/row, and is
// right-handed seen from above (counter-clockwise point order on the floor).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::camera {

struct TargetDescription {
  enum class Kind { kSquare, kChessboard };
  Kind kind = Kind::kSquare;
  double side_m = 0.21;  // square: side; chessboard: size of one chessboard square
  int cols = 0;          // chessboard inner corners per row
  int rows = 0;          // chessboard inner corners per column

  static TargetDescription Square(double side_m) { return {Kind::kSquare, side_m, 0, 0}; }
  static TargetDescription Chessboard(int cols, int rows, double square_size_m) {
    return {Kind::kChessboard, square_size_m, cols, rows};
  }
};

// kInvalidArgument for a non-positive or non-finite size or a board under 2x2 corners.
Expected<void> Validate(const TargetDescription& target);
// "white square, side 0.210 m" / "chessboard 9x6 inner corners, squares 0.025 m".
std::string Describe(const TargetDescription& target);

// Points in the target frame (metres), in detection order: square (0,0), (s,0), (s,s), (0,s);
// chessboard corner (i, j) at index j * cols + i, at (i * S, j * S).
std::vector<Point2> ModelPoints(const TargetDescription& target);
// The segments whose floor length phase 1 knows: the square's four sides and two diagonals;
// every chessboard cell's sides and diagonals.
std::vector<std::pair<int, int>> KnownSegments(const TargetDescription& target);
// Re-orderings of the points that leave the target looking the same (which physical point is
// "point 0" is unknown across views): the square's four rotations; the board's 180 degree turn
// (and its four rotations when cols == rows).
std::vector<std::vector<int>> Symmetries(const TargetDescription& target);

// Finds the chessboard's inner corners (cv::findChessboardCorners, then cornerSubPix) in an
// 8-bit grey or BGR image, ordered as ModelPoints with a right-handed floor frame.
// kIllPosed when the board is not found.
Expected<std::vector<Point2>> DetectChessboard(const cv::Mat& image, int cols, int rows);

// Parses "COLSxROWS" (e.g. "9x6"); kUsage on anything else.
Expected<std::pair<int, int>> ParseBoardSize(const std::string& text);

}  // namespace floornav::camera
