// Small helpers shared by the simulator's CLI commands (render, record, world-image).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::sim {

// "x,y,yaw" (m, m, rad) -> Pose2; kUsage on malformed or non-finite input.
Expected<Pose2> ParsePose(const std::string& text);
// "x1,y1;x2,y2;..." -> points; kUsage on malformed or non-finite input.
Expected<std::vector<Point2>> ParsePath(const std::string& text);
// Label image written to PNG as is would look black: this keeps the values 0/1/2 in a form
// both readable by tools (value / 100 recovers the label) and visible: 0, 100, 200.
cv::Mat LabelsForDisplay(const cv::Mat& labels);
// The inverse of LabelsForDisplay (values 0, 100, 200 -> 0, 1, 2); raw 0/1/2 accepted too.
cv::Mat LabelsFromDisplay(const cv::Mat& image);

}  // namespace floornav::sim
