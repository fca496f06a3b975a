// The JSON views the web API sends (docs/web.md): a session snapshot, a map layer, and the
// bounded-depth check run on request bodies before they are parsed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "floornav/app/web/session.h"

namespace floornav::app::web {

// A number rounded to millimetres (0 when not finite: JSON has no NaN).
double Round3(double v);
// [x, y] rounded to millimetres.
nlohmann::json PointJson(Point2 p);
// {"x", "y", "yaw_rad"} rounded to millimetres.
nlohmann::json PoseJson(const Pose2& p);
// At most about `max_points` of `points`, evenly strided, the last one always kept.
nlohmann::json PointsJson(const std::vector<Point2>& points, std::size_t max_points);
// The exploration's picture as the page reads it (docs/web.md, "exploration"): null without
// one; points rounded to millimetres, the cells as sampled by the navigator (already bounded).
nlohmann::json ExplorationJson(const nav::ExplorePicture* picture);
// A snapshot as the page reads it: numbers rounded to millimetres, the trajectory thinned to a
// bounded number of points (the last one always kept).
nlohmann::json SnapshotJson(const SessionSnapshot& s);
// One map layer: its geometry and its cells as base64 of one byte per cell.
nlohmann::json MapJson(const MapLayer& layer, std::string_view name);
// Standard base64 (RFC 4648) with padding.
std::string Base64(const std::vector<std::uint8_t>& bytes);
// The nesting depth of a JSON text (brackets outside strings), without parsing it.
std::size_t JsonNestingDepth(std::string_view text);

}  // namespace floornav::app::web
