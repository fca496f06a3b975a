// One-off measurement of relocalization in the simulator (not a test; see docs/localization.md):
//
//   localization_sim_study generate DIR TRIALS SEED [harness key=value ...]
//       builds the reference map along a tour and TRIALS kidnapped local maps (the mission's
//       pipeline, testing/sim_relocalization.h) and saves them in DIR;
//   localization_sim_study eval DIR [-v] [localizer key=value ...]
//       matches every saved local map against the reference and prints success / wrong /
//       not-localized rates and pose errors.
//
// Harness keys: world, tour, vision, max_range_m, move_m, spin_yaw_scale_error,
// half_resolution. Localizer keys: any LocalizerOptions field.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "floornav/localization/map_matcher.h"
#include "floornav/localization/match_picture.h"
#include "floornav/mapping/map_image.h"
#ifndef FLOORNAV_STUDY_EVAL_ONLY
#include "floornav/localization/testing/sim_relocalization.h"
#endif
#include "floornav/mapping/map_io.h"

namespace fl = floornav::localization;
using floornav::Pose2;

namespace {

struct Setter {
  std::string key, value;
  bool found = false;
  void operator()(const char* name, double& v) {
    if (key == name) v = std::stod(value), found = true;
  }
  void operator()(const char* name, int& v) {
    if (key == name) v = std::stoi(value), found = true;
  }
  void operator()(const char* name, bool& v) {
    if (key == name) v = value == "1" || value == "true", found = true;
  }
  void operator()(const char* name, std::string& v) {
    if (key == name) v = value, found = true;
  }
};

bool Split(const std::string& kv, std::string& k, std::string& v) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) return false;
  k = kv.substr(0, eq);
  v = kv.substr(eq + 1);
  return true;
}

#ifndef FLOORNAV_STUDY_EVAL_ONLY
int Generate(const std::string& dir, int trials, int seed, const std::vector<std::string>& args) {
  fl::testing::SimRelocalizationOptions o;
  for (const auto& a : args) {
    std::string k, v;
    if (!Split(a, k, v)) return 2;
    if (k == "world")
      o.world = v;
    else if (k == "tour")
      o.tour = v;
    else if (k == "vision")
      o.vision = v == "1" || v == "true";
    else if (k == "max_range_m")
      o.max_range_m = std::stod(v);
    else if (k == "move_m")
      o.move_m = std::stod(v);
    else if (k == "moves")
      o.moves = std::stoi(v);
    else if (k == "local_max_range_m")
      o.local_max_range_m = std::stod(v);
    else if (k == "spin_yaw_scale_error")
      o.spin_yaw_scale_error = std::stod(v);
    else if (k == "half_resolution")
      o.half_resolution = v == "1" || v == "true";
    else {
      std::fprintf(stderr, "unknown harness key %s\n", k.c_str());
      return 2;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto h = fl::testing::SimRelocalization::Make(o);
  if (!h) {
    std::fprintf(stderr, "%s\n", h.error().ToString().c_str());
    return 1;
  }
  std::printf("reference built in %.1f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (!floornav::mapping::SaveRosMap((*h)->reference(), dir + "/reference.yaml")) return 1;
  if (!floornav::mapping::SaveRosMap((*h)->truth(), dir + "/truth.yaml")) return 1;
  std::mt19937_64 rng(seed);
  std::ofstream csv(dir + "/trials.csv");
  for (int i = 0; i < trials; ++i) {
    const auto pose = (*h)->RandomKidnapPose(rng);
    if (!pose) return 1;
    const auto trial = (*h)->BuildLocalMap(*pose);
    char name[64];
    std::snprintf(name, sizeof name, "/local_%03d.yaml", i);
    if (!floornav::mapping::SaveRosMap(trial.local, dir + name)) return 1;
    csv << name + 1 << ' ' << trial.T_global_local.x << ' ' << trial.T_global_local.y << ' '
        << trial.T_global_local.yaw_rad << std::endl;
    std::printf("trial %d at (%.2f %.2f %.0f)\n", i, pose->x, pose->y,
                floornav::RadToDeg(pose->yaw_rad));
    std::fflush(stdout);
  }
  return 0;
}

#endif

int Eval(const std::string& dir, const std::vector<std::string>& args) {
  fl::LocalizerOptions o;
  bool verbose = false;
  std::string reference = "reference.yaml";
  std::string pictures;  // DIR: the local map drawn at the true pose (and at the found one)
  for (const auto& a : args) {
    if (a == "-v") {
      verbose = true;
      continue;
    }
    Setter s;
    if (!Split(a, s.key, s.value)) return 2;
    if (s.key == "reference") {
      reference = s.value;
      continue;
    }
    if (s.key == "pictures") {
      pictures = s.value;
      continue;
    }
    fl::VisitFields(o, s);
    if (!s.found) {
      std::fprintf(stderr, "unknown localizer key %s\n", s.key.c_str());
      return 2;
    }
  }
  auto global = floornav::mapping::LoadRosMap(dir + "/" + reference);
  if (!global) return 1;
  const fl::MapMatcher matcher(*global, o);
  if (!pictures.empty()) {
    fl::PictureOptions po;
    po.pixels_per_m = 30;
    (void)floornav::mapping::SaveMapImage(
        fl::DrawMatch(*global, matcher.global_segments(), matcher.global_angles(), nullptr, {}, o,
                      po),
        pictures + "/reference.png");
  }
  std::ifstream csv(dir + "/trials.csv");
  std::string name;
  double x, y, yaw;
  int n = 0, ok = 0, near = 0, wrong = 0, notloc = 0, ambiguous = 0, wrong_any = 0;
  std::vector<double> errs;
  int truth_found = 0;
  double ms = 0;
  while (csv >> name >> x >> y >> yaw) {
    auto local = floornav::mapping::LoadRosMap(dir + "/" + name);
    if (!local) return 1;
    const Pose2 truth{x, y, yaw};
    const auto t0 = std::chrono::steady_clock::now();
    auto r = matcher.Match(*local);
    ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!r) return 1;
    ++n;
    const double em = floornav::Distance(r->T_global_local.translation(), truth.translation());
    const double ed =
        floornav::RadToDeg(std::abs(floornav::AngleDifference(r->T_global_local.yaw_rad, yaw)));
    const bool correct = em <= 0.15 && ed <= 3.0;
    const bool close = em <= 0.4 && ed <= 6.0;
    if (!close) ++wrong_any;
    if (r->status == fl::LocalizationResult::kLocalized) {
      if (correct) {
        ++ok;
        errs.push_back(em);
      } else if (close) {
        ++near;
      } else {
        ++wrong;
      }
    } else if (r->status == fl::LocalizationResult::kAmbiguous) {
      ++ambiguous;
    } else {
      ++notloc;
    }
    if (!pictures.empty()) {
      fl::PictureOptions po;
      po.min_corner = {x - 5, y - 5};
      po.max_corner = {x + 5, y + 5};
      po.pixels_per_m = 40;
      const std::string base = pictures + "/" + name.substr(0, name.size() - 5);
      (void)floornav::mapping::SaveMapImage(
          fl::DrawMatch(*global, matcher.global_segments(), matcher.global_angles(), &*local, truth,
                        o, po),
          base + "-true.png");
      if (r->status == fl::LocalizationResult::kLocalized && !(em <= 0.15 && ed <= 3.0)) {
        po.min_corner = {r->T_global_local.x - 5, r->T_global_local.y - 5};
        po.max_corner = {r->T_global_local.x + 5, r->T_global_local.y + 5};
        (void)floornav::mapping::SaveMapImage(
            fl::DrawMatch(*global, matcher.global_segments(), matcher.global_angles(), &*local,
                          r->T_global_local, o, po),
            base + "-found.png");
      }
    }
    int true_rank = -1;
    for (std::size_t k = 0; k < r->candidates.size(); ++k) {
      const Pose2& T = r->candidates[k].T_global_local;
      if (floornav::Distance(T.translation(), truth.translation()) < 0.3 &&
          std::abs(floornav::AngleDifference(T.yaw_rad, yaw)) < floornav::DegToRad(5)) {
        true_rank = static_cast<int>(k);
        break;
      }
    }
    if (true_rank >= 0) ++truth_found;
    if (verbose) {
      auto near = matcher.MatchNear(*local, truth, 0.3, 0.06);
      if (near && near->candidates.empty()) std::printf("  [near: %s]", near->reason.c_str());
      if (r->candidates.size() > 1) {
        const Pose2& T2 = r->candidates[1].T_global_local;
        std::printf("  second at %.2f m %.0f deg from truth;",
                    floornav::Distance(T2.translation(), truth.translation()),
                    floornav::RadToDeg(std::abs(floornav::AngleDifference(T2.yaw_rad, yaw))));
      }
      std::printf("  rank of truth %d of %zu; score at truth %.2f best %.2f second %.2f;",
                  true_rank, r->candidates.size(),
                  near && !near->candidates.empty() ? near->candidates[0].score : -1.0, r->score,
                  r->candidates.size() > 1 ? r->candidates[1].score : -1.0);
      const auto& b = r->candidates.empty() ? fl::Candidate{} : r->candidates.front();
      std::printf(
          "%s (%.2f %.2f %4.0f) %-13s err %5.2f m %5.1f deg conf %.2f matched %.2f agree %.2f "
          "segs %d angles %d wall %.1f m %s\n",
          name.c_str(), x, y, floornav::RadToDeg(yaw), fl::ToString(r->status), em, ed,
          r->confidence, b.matched_fraction, b.agreement, r->local_segments, r->local_angles,
          r->local_wall_length_m, r->reason.c_str());
    }
  }
  std::sort(errs.begin(), errs.end());
  std::printf(
      "%d trials: success %.1f%%  near(<=0.4m,6deg) %.1f%%  wrong %.1f%%  ambiguous %.1f%%  "
      "not-localized %.1f%%  | best pose wrong (any status) %.1f%% | median err %.3f m  p90 "
      "%.3f m | %.1f ms/match | truth among candidates %.1f%%\n",
      n, 100.0 * ok / n, 100.0 * near / n, 100.0 * wrong / n, 100.0 * ambiguous / n,
      100.0 * notloc / n, 100.0 * wrong_any / n, errs.empty() ? 0 : errs[errs.size() / 2],
      errs.empty() ? 0 : errs[errs.size() * 9 / 10], ms / std::max(1, n), 100.0 * truth_found / n);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
#ifndef FLOORNAV_STUDY_EVAL_ONLY
  if (args.size() >= 4 && args[0] == "generate") {
    return Generate(args[1], std::stoi(args[2]), std::stoi(args[3]),
                    {args.begin() + 4, args.end()});
  }
#endif
  if (args.size() >= 2 && args[0] == "eval") return Eval(args[1], {args.begin() + 2, args.end()});
  std::fprintf(stderr,
               "usage: localization_sim_study generate DIR TRIALS SEED [key=value...]\n"
               "       localization_sim_study eval DIR [-v] [key=value...]\n");
  return 2;
}
