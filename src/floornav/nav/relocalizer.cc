#include "floornav/nav/relocalizer.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "floornav/nav/internal/options_check.h"

namespace floornav::nav {

using detail::NonNegative;
using detail::Positive;

namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::optional<Point2> WeakDirection(const std::vector<localization::Segment>& segments,
                                    double min_ratio) {
  double a = 0, b = 0, c = 0;  // [a b; b c]
  for (const auto& s : segments) {
    const double l = s.length_m();
    if (l <= 0) continue;
    const double nx = -(s.end.y - s.start.y) / l, ny = (s.end.x - s.start.x) / l;
    a += l * nx * nx;
    b += l * nx * ny;
    c += l * ny * ny;
  }
  const double mean = 0.5 * (a + c), spread = std::hypot(0.5 * (a - c), b);
  const double strong = mean + spread, weak = mean - spread;
  if (!(strong > 0) || weak >= min_ratio * strong) return std::nullopt;
  // Eigenvector of the weak eigenvalue: (b, weak - a), or (weak - c, b).
  Point2 v = std::abs(b) > 1e-12 ? Point2{b, weak - a} : (a < c ? Point2{1, 0} : Point2{0, 1});
  return (1.0 / Norm(v)) * v;
}

Pose2 WithoutShiftAlong(Point2 axis, const PoseFrames& pose, const Pose2& corrected) {
  const Pose2 base = corrected * pose.T_odom_base;
  const Point2 shift = base.translation() - pose.T_map_base.translation();
  const double along = Dot(shift, axis);
  const Point2 kept = base.translation() - along * axis;
  return Pose2{kept.x, kept.y, base.yaw_rad} * Inverse(pose.T_odom_base);
}

Expected<void> Validate(const RelocalizationOptions& o) {
  FLOORNAV_NAV_TRY(Positive(o.period_s, "period_s"));
  FLOORNAV_NAV_TRY(Positive(o.local_map_travel_m, "local_map_travel_m"));
  FLOORNAV_NAV_TRY(Positive(o.search_radius_m, "search_radius_m"));
  FLOORNAV_NAV_TRY(Positive(o.search_yaw_rad, "search_yaw_rad"));
  FLOORNAV_NAV_TRY(NonNegative(o.min_confidence, "min_confidence"));
  FLOORNAV_NAV_TRY(Positive(o.max_correction_m, "max_correction_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.track_min_constraint_ratio, "track_min_constraint_ratio"));
  FLOORNAV_NAV_TRY(Positive(o.global_turn_radps, "global_turn_radps"));
  FLOORNAV_NAV_TRY(Positive(o.global_attempt_period_s, "global_attempt_period_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.global_min_confidence, "global_min_confidence"));
  if (o.global_confirmations < 1)
    return MakeError(ErrorCode::kConfig, "global_confirmations must be >= 1");
  if (o.global_spot_attempts < 1)
    return MakeError(ErrorCode::kConfig, "global_spot_attempts must be >= 1");
  FLOORNAV_NAV_TRY(NonNegative(o.global_move_m, "global_move_m"));
  FLOORNAV_NAV_TRY(Positive(o.global_timeout_s, "global_timeout_s"));
  FLOORNAV_NAV_TRY(NonNegative(o.estimate_base_m, "estimate_base_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.estimate_drift_per_m, "estimate_drift_per_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.estimate_yaw_rad, "estimate_yaw_rad"));
  FLOORNAV_NAV_TRY(NonNegative(o.estimate_yaw_drift_per_m, "estimate_yaw_drift_per_m"));
  FLOORNAV_NAV_TRY(NonNegative(o.sonar_tolerance_m, "sonar_tolerance_m"));
  if (!(o.sonar_max_contradicted >= 0.0 && o.sonar_max_contradicted <= 1.0))
    return MakeError(ErrorCode::kConfig, "sonar_max_contradicted must be in [0, 1]");
  return {};
}

bool AgreesWithEstimate(const RelocalizationOptions& o, const Pose2& candidate,
                        const Pose2& estimate, double travel_m) {
  const double travel = std::max(0.0, travel_m);
  const double radius = o.estimate_base_m + o.estimate_drift_per_m * travel;
  const double yaw = o.estimate_yaw_rad + o.estimate_yaw_drift_per_m * travel;
  return Distance(candidate.translation(), estimate.translation()) <= radius &&
         std::abs(AngleDifference(candidate.yaw_rad, estimate.yaw_rad)) <= yaw;
}

SonarCheck CheckSonar(const mapping::OccupancyGrid& map,
                      const std::vector<robot::SonarTransducer>& layout,
                      const robot::SonarScan& scan, const Pose2& T_map_base, double tolerance_m) {
  SonarCheck check;
  const std::size_t n = std::min(layout.size(), scan.ranges_m.size());
  const double step = map.resolution_m() / 2;
  for (std::size_t i = 0; i < n; ++i) {
    const double range = scan.ranges_m[i];
    if (!std::isfinite(range) || range < scan.min_range_m) continue;
    const Pose2 T_map_sonar = T_map_base * layout[i].T_base_sonar;
    const Point2 origin = T_map_sonar.translation();
    const Point2 dir{std::cos(T_map_sonar.yaw_rad), std::sin(T_map_sonar.yaw_rad)};
    // The first mapped obstacle on the beam's axis within the sonar's range.
    std::optional<double> wall;
    for (double r = scan.min_range_m; r < scan.max_range_m; r += step)
      if (map.StateAt(origin + r * dir) == mapping::CellState::kOccupied) {
        wall = r;
        break;
      }
    if (!wall) continue;
    ++check.rays;
    check.contradicted += range > *wall + tolerance_m;
  }
  return check;
}

Consistency CheckConsistency(const mapping::OccupancyGrid& ref,
                             const mapping::OccupancyGrid& local_grid, const Pose2& T_map_local) {
  Consistency c;
  const auto near = [&](Point2 p, double r, mapping::CellState want) {
    const double step = ref.resolution_m();
    for (double dy = -r; dy <= r + 1e-9; dy += step)
      for (double dx = -r; dx <= r + 1e-9; dx += step)
        if (ref.StateAt(p + Point2{dx, dy}) == want) return true;
    return false;
  };
  long known = 0, overlap = 0, free_n = 0, free_ok = 0, wall_n = 0, wall_ok = 0;
  const auto& g = local_grid.geometry();
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const mapping::CellState s = local_grid.at(x, y);
      if (s == mapping::CellState::kUnknown) continue;
      ++known;
      const Point2 p = T_map_local * g.CellCenter({x, y});
      const mapping::CellState r = ref.StateAt(p);
      if (r == mapping::CellState::kUnknown) continue;
      ++overlap;
      if (s == mapping::CellState::kFree) {
        ++free_n;
        if (r == mapping::CellState::kFree || near(p, 0.1, mapping::CellState::kFree)) ++free_ok;
      } else {
        ++wall_n;
        if (r == mapping::CellState::kOccupied || near(p, 0.15, mapping::CellState::kOccupied))
          ++wall_ok;
      }
    }
  c.overlap = known > 0 ? static_cast<double>(overlap) / known : 0.0;
  c.free = free_n > 0 ? static_cast<double>(free_ok) / free_n : 0.0;
  c.walls = wall_n > 0 ? static_cast<double>(wall_ok) / wall_n : 0.0;
  return c;
}

Relocalizer::Relocalizer(const RelocalizationOptions& options,
                         const localization::LocalizerOptions& matcher,
                         const mapping::VoteGridOptions& grid, const SafetyOptions& safety,
                         double robot_width_m, double safety_margin_m,
                         std::vector<robot::SonarTransducer> sonar_layout)
    : options_(options),
      matcher_options_(matcher),
      grid_options_(grid),
      safety_(safety),
      robot_width_m_(robot_width_m),
      safety_margin_m_(safety_margin_m),
      sonar_layout_(std::move(sonar_layout)),
      local_(grid) {}

void Relocalizer::SetReference(mapping::OccupancyGrid reference, Timestamp now) {
  matcher_ = std::make_unique<localization::MapMatcher>(reference, matcher_options_);
  reference_ = std::move(reference);
  local_ = mapping::VoteGrid(grid_options_);
  local_travel_ = 0.0;
  last_track_ = now;
}

void Relocalizer::IntegrateFrame(const mapping::FramePipeline& pipeline, const cv::Mat& mask,
                                 const Pose2& T_local_base) {
  if (!reference_) return;
  (void)pipeline.IntegrateMask(mask, T_local_base, local_);
}

void Relocalizer::AddMotion(double distance_m, double turn_rad) {
  local_travel_ += distance_m;
  global_travel_ += distance_m;
  turned_ += turn_rad;
  moved_ += distance_m;
}

Expected<localization::LocalizationResult> Relocalizer::MatchGlobally(double& ms) const {
  if (!matcher_) return MakeError(ErrorCode::kNotLocalized, "no reference map");
  const mapping::OccupancyGrid local_grid = local_.ToOccupancyGrid();
  if (local_grid.width() == 0) return MakeError(ErrorCode::kNotLocalized, "local map is empty");
  const auto t0 = std::chrono::steady_clock::now();
  auto result = matcher_->Match(local_grid);
  ms = MsSince(t0);
  return result;
}

std::optional<MapCorrection> Relocalizer::Track(Timestamp now, const PoseFrames& pose, double& ms) {
  const RelocalizationOptions& o = options_;
  if (!matcher_ || !o.tracking) return std::nullopt;
  if (ToSeconds(now - last_track_) < o.period_s) return std::nullopt;
  last_track_ = now;
  if (local_travel_ < 0.3 * o.local_map_travel_m) return std::nullopt;
  std::optional<MapCorrection> correction;
  const mapping::OccupancyGrid local_grid = local_.ToOccupancyGrid();
  if (local_grid.width() > 0) {
    const auto t0 = std::chrono::steady_clock::now();
    auto result = matcher_->MatchNear(local_grid, pose.T_map_odom * Inverse(pose.T_local_odom),
                                      o.search_radius_m, o.search_yaw_rad);
    ms = MsSince(t0);
    if (result && result->status == localization::LocalizationResult::kLocalized &&
        result->confidence >= o.min_confidence) {
      const Pose2 T_map_odom = result->T_global_local * pose.T_local_odom;
      const Pose2 delta = Inverse(pose.T_map_odom) * T_map_odom;
      const Point2 moved_base =
          (T_map_odom * pose.T_odom_base).translation() - pose.T_map_base.translation();
      if (Norm(moved_base) <= o.max_correction_m && std::abs(delta.yaw_rad) < o.search_yaw_rad) {
        correction = MapCorrection{T_map_odom, result->confidence};
        if (o.track_min_constraint_ratio > 0) {
          const auto weak = WeakDirection(localization::Vectorize(local_grid, matcher_->options()),
                                          o.track_min_constraint_ratio);
          if (weak) correction->T_map_odom = WithoutShiftAlong(*weak, pose, T_map_odom);
        }
      }
    }
  }
  if (local_travel_ > o.local_map_travel_m) {
    local_ = mapping::VoteGrid(grid_options_);
    local_travel_ = 0.0;
  }
  return correction;
}

void Relocalizer::StartGlobal(Timestamp now, std::optional<EstimatePrior> prior) {
  prior_ = options_.estimate_check ? prior : std::nullopt;
  global_travel_ = 0.0;
  local_ = mapping::VoteGrid(grid_options_);
  local_travel_ = 0.0;
  phase_ = Phase::kTurn;
  start_ = now;
  last_attempt_ = now;
  turned_ = 0.0;
  attempts_here_ = 0;
  spots_.clear();
  last_reason_.clear();
  confirmations_ = 0;
}

LocalizeTick Relocalizer::Step(Timestamp now, const PoseFrames& pose, double front_clearance_m,
                               double last_linear_mps, double& ms) {
  const RelocalizationOptions& o = options_;
  LocalizeTick tick;
  if (ToSeconds(now - start_) > o.global_timeout_s) {
    tick.outcome = LocalizeTick::Outcome::kTimedOut;
    return tick;
  }
  const double rate = o.global_turn_radps;
  switch (phase_) {
    case Phase::kTurn:
      return TurnStep(now, pose, ms);
    case Phase::kFace: {
      const double err = AngleDifference(move_yaw_, pose.T_odom_base.yaw_rad);
      if (std::abs(err) < 0.1) {
        phase_ = Phase::kMove;
        moved_ = 0.0;
        tick.status = fmt::format("localizing: moving {:.1f} m into free space", move_m_);
        return tick;
      }
      tick.command = {0.0, std::clamp(1.5 * err, -rate, rate)};
      return tick;
    }
    case Phase::kMove: {
      const double limit = ForwardSpeedLimit(front_clearance_m, last_linear_mps, 0.25, safety_);
      if (limit <= 0.05 || moved_ >= move_m_) {
        phase_ = Phase::kTurn;
        turned_ = 0.0;
        attempts_here_ = 0;
        return tick;
      }
      tick.command = {limit, 0.0};
      return tick;
    }
  }
  return tick;
}

// A full turn, then a match every global_attempt_period_s; after global_spot_attempts failed
// matches, on to another spot (or, with nowhere to go, another turn here).
LocalizeTick Relocalizer::TurnStep(Timestamp now, const PoseFrames& pose, double& ms) {
  const RelocalizationOptions& o = options_;
  const double rate = o.global_turn_radps;
  LocalizeTick tick;
  tick.command = {0.0, rate};
  if (turned_ < 2.0 * kPi + 0.2) {
    if (attempts_here_ == 0)
      tick.status = fmt::format("localizing: turning in place to build a local map ({:.0f} deg)",
                                RadToDeg(turned_));
    return tick;
  }
  if (attempts_here_ == 0 || ToSeconds(now - last_attempt_) >= o.global_attempt_period_s) {
    LocalizeTick matched = TryMatch(now, pose, ms);
    if (matched.outcome == LocalizeTick::Outcome::kLocalized) return matched;
    tick.status = std::move(matched.status);
  }
  if (attempts_here_ >= o.global_spot_attempts && o.global_move_m > 0) {
    spots_.push_back((pose.T_local_odom * pose.T_odom_base).translation());
    if (const auto move = ChooseMove(pose)) {
      move_yaw_ = move->first;
      move_m_ = move->second;
      phase_ = Phase::kFace;
    } else {
      turned_ = 0.0;  // nowhere to go: another turn here, then match again
      attempts_here_ = 0;
    }
  }
  return tick;
}

void Relocalizer::BuildGlobalMatcher() {
  const RelocalizationOptions& o = options_;
  localization::LocalizerOptions lo = matcher_options_;
  lo.correlative_below_angles = o.global_correlative_below_angles;
  lo.correlative_max_wall_length_m = o.global_correlative_max_wall_length_m;
  lo.correlative_keep = std::max(lo.correlative_keep, 8);
  lo.correlative_unknown_score = std::clamp(o.global_unknown_wall_score, -1.27, 1.27);
  lo.correlative_free_unknown_score = std::clamp(o.global_unknown_free_score, -1.27, 1.27);
  global_matcher_ = std::make_unique<localization::MapMatcher>(*reference_, lo);
}

// One global match of the local map (correlative search included, global_correlative_*). Its
// candidates are re-ranked on the known map (RankCandidates); the best must be confirmed by the
// next attempt (the local map keeps growing in between, and the robot may have moved) before it
// is applied.
LocalizeTick Relocalizer::TryMatch(Timestamp now, const PoseFrames& pose, double& ms) {
  const RelocalizationOptions& o = options_;
  LocalizeTick tick;
  last_attempt_ = now;
  ++attempts_here_;
  if (!reference_) return tick;
  if (!global_matcher_ || (spots_.empty() && attempts_here_ == 1)) BuildGlobalMatcher();
  Attempt attempt;
  const mapping::OccupancyGrid local_grid = local_.ToOccupancyGrid();
  if (local_grid.width() == 0) {
    attempt.why = "local map is empty";
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    auto result = global_matcher_->Match(local_grid);
    ms = MsSince(t0);
    if (!result)
      attempt.why = result.error().message;
    else
      attempt = RankCandidates(*result, pose);
  }
  last_reason_ = attempt.why;
  if (!attempt.pose) {
    confirmations_ = 0;
    tick.status = "localizing: " + attempt.why;
    return tick;
  }
  const Pose2 found = *attempt.pose;
  const Pose2 delta = Inverse(last_candidate_) * found;
  const bool agrees =
      confirmations_ > 0 && Norm(delta.translation()) < 0.3 && std::abs(delta.yaw_rad) < 0.1;
  confirmations_ = agrees ? confirmations_ + 1 : 1;
  last_candidate_ = found;
  tick.status = fmt::format("localizing: candidate ({:.2f}, {:.2f}, {:.0f} deg); {}", found.x,
                            found.y, RadToDeg(found.yaw_rad), attempt.why);
  if (confirmations_ < o.global_confirmations) return tick;
  tick.outcome = LocalizeTick::Outcome::kLocalized;
  tick.correction = {found * pose.T_local_odom, attempt.confidence};
  last_track_ = now;
  return tick;
}

// The estimate check (RelocalizationOptions::estimate_*, sonar_*) of one candidate.
std::string Relocalizer::RuledOutByEstimate(const Pose2& T_map_local,
                                            const PoseFrames& pose) const {
  if (!prior_) return {};
  const RelocalizationOptions& o = options_;
  const Pose2 candidate = T_map_local * pose.T_local_odom * pose.T_odom_base;
  const Pose2 estimate = prior_->T_map_odom * pose.T_odom_base;
  const double travel = prior_->travel_since_fix_m + global_travel_;
  if (!AgreesWithEstimate(o, candidate, estimate, travel))
    return fmt::format("{:.1f} m, {:.0f} deg from the estimate after {:.0f} m",
                       Distance(candidate.translation(), estimate.translation()),
                       RadToDeg(std::abs(AngleDifference(candidate.yaw_rad, estimate.yaw_rad))),
                       travel);
  if (last_scan_) {
    const SonarCheck sonar =
        CheckSonar(*reference_, sonar_layout_, *last_scan_, candidate, o.sonar_tolerance_m);
    if (sonar.ContradictedFraction() > o.sonar_max_contradicted)
      return fmt::format("sonar sees through {} of {} mapped obstacles", sonar.contradicted,
                         sonar.rays);
  }
  return {};
}

// The candidates re-ranked by the prior that the robot stands where the reference map knows
// the world: score times the fraction of the local map on known reference cells, times (0.5 +
// the fraction of its walls that match reference wall segments: a second, segment-based
// opinion on the point-based score). The best of those that pass the cell check with at least
// global_min_overlap must beat every other candidate the cell check does not rule out (floor,
// walls) by global_min_confidence. Candidates the estimate check rules out take no part.
Relocalizer::Attempt Relocalizer::RankCandidates(const localization::LocalizationResult& result,
                                                 const PoseFrames& pose) const {
  const RelocalizationOptions& o = options_;
  Attempt attempt;
  const mapping::OccupancyGrid local_grid = local_.ToOccupancyGrid();
  const std::size_t n = std::min<std::size_t>(result.candidates.size(), 8);
  std::vector<Consistency> checks(n);
  std::vector<double> key(n);
  std::vector<char> ruled_out(n, 0);
  std::optional<std::size_t> best;
  int passing = 0;
  std::string estimate_why;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& cand = result.candidates[i];
    const std::string why = RuledOutByEstimate(cand.T_global_local, pose);
    if (!why.empty()) {
      ruled_out[i] = 1;
      if (estimate_why.empty()) estimate_why = why;
      continue;
    }
    checks[i] = CheckConsistency(*reference_, local_grid, cand.T_global_local);
    key[i] = std::max(0.0, cand.score) * checks[i].overlap * (0.5 + cand.matched_fraction);
    const bool ok = checks[i].Passes() && checks[i].overlap >= o.global_min_overlap;
    passing += ok;
    if (ok && (!best || key[i] > key[*best])) best = i;
  }
  if (!best && !estimate_why.empty()) {
    attempt.why = fmt::format("{} ({}); no candidate agrees with the estimate (first: {})",
                              localization::ToString(result.status), result.reason, estimate_why);
    return attempt;
  }
  if (!best) {
    const Consistency c = n > 0 ? checks[0] : Consistency{};
    attempt.why = fmt::format(
        "{} ({}); no candidate passes the cell check (best: overlap {:.0f}%, floor {:.0f}%, "
        "walls {:.0f}%)",
        localization::ToString(result.status), result.reason, 100 * c.overlap, 100 * c.free,
        100 * c.walls);
    return attempt;
  }
  double runner_up = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (i != *best && !ruled_out[i] && checks[i].free >= 0.95 && checks[i].walls >= 0.65)
      runner_up = std::max(runner_up, key[i]);
  const double margin = key[*best] > 0 ? 1.0 - runner_up / key[*best] : 0.0;
  if (margin >= o.global_min_confidence) {
    attempt.pose = result.candidates[*best].T_global_local;
    attempt.confidence = margin;
  }
  const Consistency& c = checks[*best];
  attempt.why = fmt::format(
      "{}; best candidate on the known map: #{} of {} ({} pass), overlap {:.0f}%, floor "
      "{:.0f}%, walls {:.0f}%, margin {:.2f} over the next not ruled out (need {:.2f})",
      localization::ToString(result.status), *best + 1, n, passing, 100 * c.overlap, 100 * c.free,
      100 * c.walls, margin, o.global_min_confidence);
  return attempt;
}

// Where to look next when the matches at this spot failed: the direction (odom frame) with
// the longest run of free space in the local map for the robot's whole width, preferring
// ends away from the spots already turned at; the distance to drive (<= global_move_m).
std::optional<std::pair<double, double>> Relocalizer::ChooseMove(const PoseFrames& pose) const {
  const RelocalizationOptions& o = options_;
  const Pose2 T_local_base = pose.T_local_odom * pose.T_odom_base;
  const Point2 p = T_local_base.translation();
  const double step = grid_options_.resolution_m;
  const double clearance = robot_width_m_ / 2 + safety_margin_m_ + 0.15;
  const double max_run = o.global_move_m + clearance;
  std::optional<std::pair<double, double>> best;
  double best_score = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < 36; ++k) {
    const double a = 2 * kPi * k / 36;
    const Point2 dir{std::cos(a), std::sin(a)};
    const Point2 side{-dir.y, dir.x};
    double run = max_run;
    for (double off : {-robot_width_m_ / 2, 0.0, robot_width_m_ / 2}) {
      // The camera does not see the floor right around the robot: unknown cells there are
      // taken as free (the body stands on them).
      double r = 0.0;
      while (r < run) {
        const mapping::CellState s = local_.StateAt(p + off * side + (r + step) * dir);
        if (s != mapping::CellState::kFree && !(s == mapping::CellState::kUnknown && r < 0.7))
          break;
        r += step;
      }
      run = std::min(run, r);
    }
    const double drive = run - clearance;
    if (drive < 0.3) continue;
    const Point2 end = p + drive * dir;
    double novelty = 2.0;
    for (Point2 v : spots_) novelty = std::min(novelty, Distance(v, end));
    const double score = novelty + 0.5 * drive;
    if (score > best_score) {
      best_score = score;
      best = std::make_pair(a - pose.T_local_odom.yaw_rad, drive);
    }
  }
  return best;
}

}  // namespace floornav::nav
