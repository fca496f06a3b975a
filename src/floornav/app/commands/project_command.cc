// floornav project --camera camera.yaml (--pixel u,v | --point x,y) [--json]
// Eq. 8 (pixel -> base_link floor point, or "above the horizon") and eq. 7 (floor point ->
// pixel) with a calibrated camera file.
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/camera/camera_file.h"
#include "floornav/core/json_text.h"

namespace floornav::app {
namespace {

struct ProjectArgs {
  std::string camera;
  std::string pixel;
  std::string point;
};

Expected<Point2> ParsePair(const std::string& text, const char* flag) {
  const auto comma = text.find(',');
  auto fail = [&] {
    return MakeError(ErrorCode::kUsage,
                     "{} expects two finite numbers A,B (e.g. 384,500), got '{}'", flag, text);
  };
  if (comma == std::string::npos) return fail();
  const std::string a = text.substr(0, comma), b = text.substr(comma + 1);
  char* end = nullptr;
  const double x = std::strtod(a.c_str(), &end);
  if (a.empty() || *end != '\0') return fail();
  const double y = std::strtod(b.c_str(), &end);
  if (b.empty() || *end != '\0') return fail();
  if (!std::isfinite(x) || !std::isfinite(y)) return fail();
  return Point2{x, y};
}

Expected<void> Run(const ProjectArgs& args, const GlobalOptions& globals) {
  if (args.pixel.empty() == args.point.empty()) {
    return MakeError(ErrorCode::kUsage, "give exactly one of --pixel u,v or --point x,y");
  }
  // Usage errors first, before touching any file.
  if (!args.pixel.empty()) {
    if (auto px = ParsePair(args.pixel, "--pixel"); !px) return tl::unexpected(px.error());
  } else if (auto pt = ParsePair(args.point, "--point"); !pt) {
    return tl::unexpected(pt.error());
  }
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  auto file = camera::LoadCameraFile(args.camera, config->camera.file);
  if (!file) return tl::unexpected(file.error());
  const camera::FloorCamera& cam = file->camera;
  const char* frame = file->has_floor_to_base ? "base_link" : "floor frame F (no phase 2 yet)";
  if (!args.pixel.empty()) {
    auto px = ParsePair(args.pixel, "--pixel");
    if (!px) return tl::unexpected(px.error());
    const bool inside = px->x >= -0.5 && px->y >= -0.5 && px->x <= cam.width_px - 0.5 &&
                        px->y <= cam.height_px - 0.5;
    const auto p = camera::PixelToBase(cam, *px);
    if (globals.json) {
      nlohmann::json j = {{"pixel", {px->x, px->y}},
                          {"inside_image", inside},
                          {"above_horizon", !p.has_value()},
                          {"frame", file->has_floor_to_base ? "base_link" : "floor"}};
      if (p) j["point"] = {p->x, p->y};
      std::puts(JsonText(j, 2).c_str());
    } else if (p) {
      std::printf("pixel (%.2f, %.2f) -> floor point (%.4f, %.4f) m in %s%s\n", px->x, px->y, p->x,
                  p->y, frame, inside ? "" : " (pixel outside the image)");
    } else {
      std::printf("pixel (%.2f, %.2f) is above the horizon: it sees no floor\n", px->x, px->y);
    }
    return {};
  }
  auto pt = ParsePair(args.point, "--point");
  if (!pt) return tl::unexpected(pt.error());
  const auto px = camera::BaseToPixel(cam, *pt);
  const bool inside = px && px->x >= -0.5 && px->y >= -0.5 && px->x <= cam.width_px - 0.5 &&
                      px->y <= cam.height_px - 0.5;
  if (globals.json) {
    nlohmann::json j = {{"point", {pt->x, pt->y}},
                        {"behind_camera", !px.has_value()},
                        {"inside_image", inside},
                        {"frame", file->has_floor_to_base ? "base_link" : "floor"}};
    if (px) j["pixel"] = {px->x, px->y};
    std::puts(JsonText(j, 2).c_str());
  } else if (px) {
    std::printf("floor point (%.4f, %.4f) m in %s -> pixel (%.2f, %.2f)%s\n", pt->x, pt->y, frame,
                px->x, px->y, inside ? "" : " (outside the image)");
  } else {
    std::printf("floor point (%.4f, %.4f) m is behind the camera: no pixel\n", pt->x, pt->y);
  }
  return {};
}

FLOORNAV_COMMAND(project, "project",
                 "Map a pixel to its floor point (eq. 8) or a floor point to its pixel (eq. 7)") {
  auto args = std::make_shared<ProjectArgs>();
  cmd.add_option("--camera", args->camera, "camera file from 'calibrate robot'")->required();
  cmd.add_option("--pixel", args->pixel, "pixel u,v (u right, v down)")->type_name("U,V");
  cmd.add_option("--point", args->point, "floor point x,y in base_link (m)")->type_name("X,Y");
  return [args](const GlobalOptions& globals) { return Run(*args, globals); };
}

}  // namespace
}  // namespace floornav::app
