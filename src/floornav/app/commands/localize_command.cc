// floornav localize --map GLOBAL.yaml --local LOCAL.yaml [--profile likelihood|paper]
//                   [--near x,y,yaw --radius M --yaw-window DEG] [--picture OUT.png] [--json]
// Prints the pose of the local map's frame in the global map, the score, the confidence, the
// best candidates and the time. Exit 1 when not localized. --profile overrides the config's
// localization.profile: "likelihood" (any occupancy map) or "paper" (paper §5 alone).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/image_io.h"
#include "floornav/core/json_text.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/localization/match_picture.h"
#include "floornav/mapping/map_io.h"

namespace floornav::app {
namespace {

struct LocalizeArgs {
  std::string map;
  std::string local;
  std::string near;
  double radius_m = 2.0;
  double yaw_window_deg = 20.0;
  std::string picture;
  std::string profile;  // empty: the config's
  int show = 5;
};

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Expected<Pose2> ParsePose(const std::string& text) {
  double x = 0, y = 0, yaw = 0;
  char c1 = 0, c2 = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%lf %c %lf %c %lf %c", &x, &c1, &y, &c2, &yaw, &extra) != 5 ||
      c1 != ',' || c2 != ',' || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(yaw)) {
    return MakeError(ErrorCode::kUsage, "--near expects x,y,yaw_deg (three numbers), got '{}'",
                     text);
  }
  return Pose2{x, y, DegToRad(yaw)};
}

nlohmann::json PoseJson(const Pose2& p) {
  return {{"x", p.x}, {"y", p.y}, {"yaw_deg", RadToDeg(p.yaw_rad)}};
}

Expected<void> Run(const LocalizeArgs& args, const GlobalOptions& globals) {
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  std::optional<Pose2> near;
  if (!args.near.empty()) {
    auto p = ParsePose(args.near);
    if (!p) return tl::unexpected(p.error());
    near = *p;
  }
  if (!(args.radius_m > 0) || !(args.yaw_window_deg > 0)) {
    return MakeError(ErrorCode::kUsage, "--radius and --yaw-window must be positive");
  }
  if (!args.profile.empty()) {
    config->localization.profile = args.profile;
    if (auto ok = localization::Validate(config->localization); !ok) {
      return MakeError(ErrorCode::kUsage, "--profile: {}", ok.error().message);
    }
  }
  const auto t_load = std::chrono::steady_clock::now();
  auto global = mapping::LoadRosMap(args.map);
  if (!global) return tl::unexpected(Annotate(global.error(), "--map"));
  auto local = mapping::LoadRosMap(args.local);
  if (!local) return tl::unexpected(Annotate(local.error(), "--local"));
  const double load_ms = MsSince(t_load);
  const auto t_pre = std::chrono::steady_clock::now();
  const localization::MapMatcher matcher(*global, config->localization);
  matcher.Precompute();
  const double precompute_ms = MsSince(t_pre);
  const auto t_match = std::chrono::steady_clock::now();
  auto result = near
                    ? matcher.MatchNear(*local, *near, args.radius_m, DegToRad(args.yaw_window_deg))
                    : matcher.Match(*local);
  const double match_ms = MsSince(t_match);
  if (!result) return tl::unexpected(result.error());
  const auto& r = *result;
  const bool has_pose = r.status != localization::LocalizationResult::kNotLocalized;

  if (!args.picture.empty()) {
    localization::PictureOptions picture;
    if (has_pose) {
      // Crop around the local map's footprint.
      const auto& g = local->geometry();
      Point2 lo{1e18, 1e18}, hi{-1e18, -1e18};
      for (Point2 c :
           {g.origin, g.origin + Point2{g.width_m(), 0}, g.origin + Point2{0, g.height_m()},
            g.origin + Point2{g.width_m(), g.height_m()}}) {
        const Point2 p = r.T_global_local * c;
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
        hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
      }
      picture.min_corner = lo - Point2{3, 3};
      picture.max_corner = hi + Point2{3, 3};
    } else {
      picture.pixels_per_m = 10;
    }
    const cv::Mat image = localization::DrawMatch(
        *global, matcher.global_segments(), matcher.global_angles(), has_pose ? &*local : nullptr,
        r.T_global_local, config->localization, picture);
    if (auto ok = WriteImageAtomic(args.picture, image); !ok) return ok;
  }

  if (globals.json) {
    nlohmann::json j;
    j["status"] = localization::ToString(r.status);
    j["profile"] = config->localization.profile;
    if (has_pose) j["pose"] = PoseJson(r.T_global_local);
    j["score"] = r.score;
    j["confidence"] = r.confidence;
    j["reason"] = r.reason;
    j["candidates"] = nlohmann::json::array();
    for (const auto& c : r.candidates) {
      j["candidates"].push_back({{"pose", PoseJson(c.T_global_local)},
                                 {"score", c.score},
                                 {"angle_vote", c.angle_vote},
                                 {"segment_score", c.segment_score},
                                 {"matched_fraction", c.matched_fraction},
                                 {"agreement", c.agreement}});
    }
    j["local_segments"] = r.local_segments;
    j["local_angles"] = r.local_angles;
    j["global_angles"] = r.global_angles;
    j["hypotheses"] = r.hypotheses;
    j["time_ms"] = {{"load", load_ms}, {"precompute", precompute_ms}, {"match", match_ms}};
    std::printf("%s\n", JsonText(j, 2).c_str());
  } else {
    if (has_pose) {
      std::printf("pose of the local map in the global map: x %.3f m  y %.3f m  yaw %.2f deg\n",
                  r.T_global_local.x, r.T_global_local.y, RadToDeg(r.T_global_local.yaw_rad));
    }
    std::printf("status %s  score %.1f  confidence %.2f%s%s\n", localization::ToString(r.status),
                r.score, r.confidence, r.reason.empty() ? "" : "  - ", r.reason.c_str());
    if (!r.candidates.empty()) {
      const bool paper = config->localization.profile == "paper";
      std::printf(paper
                      ? "candidates (x m, y m, yaw deg: score = (vote + segments) x agreement):\n"
                      : "candidates (x m, y m, yaw deg: likelihood field score per wall point):\n");
      for (int i = 0; i < static_cast<int>(r.candidates.size()) && i < args.show; ++i) {
        const auto& c = r.candidates[i];
        if (paper) {
          std::printf(
              "  %d  %8.3f %8.3f %8.2f  %7.1f = (%.1f + %.1f) x %.2f  walls matched %.0f%%\n",
              i + 1, c.T_global_local.x, c.T_global_local.y, RadToDeg(c.T_global_local.yaw_rad),
              c.score, c.angle_vote, c.segment_score, c.agreement, 100 * c.matched_fraction);
        } else {
          std::printf("  %d  %8.3f %8.3f %8.2f  %.3f\n", i + 1, c.T_global_local.x,
                      c.T_global_local.y, RadToDeg(c.T_global_local.yaw_rad), c.score);
        }
      }
    }
    std::printf("local map: %d segments, %d angles; global map: %d angles; %lld hypotheses\n",
                r.local_segments, r.local_angles, r.global_angles,
                static_cast<long long>(r.hypotheses));
    std::printf("time: load %.1f ms, global precompute %.1f ms, match %.1f ms\n", load_ms,
                precompute_ms, match_ms);
  }
  if (!has_pose) {
    return MakeError(ErrorCode::kNotLocalized, "not localized: {}", r.reason);
  }
  return {};
}

FLOORNAV_COMMAND(localize, "localize",
                 "Find the pose of a local map in a global map (likelihood field and "
                 "branch-and-bound search, or the paper's angles, votes and segments)") {
  auto args = std::make_shared<LocalizeArgs>();
  cmd.add_option("--map", args->map, "global map (ROS map_server YAML)")->required();
  cmd.add_option("--local", args->local, "local map (ROS map_server YAML)")->required();
  cmd.add_option("--near", args->near,
                 "only search near this pose of the local frame: x,y,yaw_deg (map frame)");
  cmd.add_option("--radius", args->radius_m, "with --near: search radius in metres (2)");
  cmd.add_option("--yaw-window", args->yaw_window_deg, "with --near: yaw window in degrees (20)");
  cmd.add_option("--picture", args->picture, "write a PNG of the match (local map in red)");
  cmd.add_option("--show", args->show, "candidates to print (5)");
  cmd.add_option("--profile", args->profile,
                 "likelihood (default: any occupancy map) or paper (the paper's method alone)");
  return [args](const GlobalOptions& globals) { return Run(*args, globals); };
}

}  // namespace
}  // namespace floornav::app
