// The navigator's relocalization: the kidnapped robot's local-map procedure (turn, match,
// confirm, move on) and the periodic tracking match while it drives.
#include <fmt/format.h>

#include "floornav/nav/internal/navigator_impl.h"

namespace floornav::nav {

void Navigator::Impl::ApplyCorrection(const Pose2& T_map_odom) {
  st.T_map_odom = T_map_odom;
  st.T_map_base = st.T_map_odom * st.T_odom_base;
  ++st.timings.relocalizations;
}

Navigator::Impl::Consistency Navigator::Impl::CheckConsistency(
    const mapping::OccupancyGrid& local_grid, const Pose2& T_map_local) const {
  Consistency c;
  if (!reference) return c;
  const mapping::OccupancyGrid& ref = *reference;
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

// One global match of the local map (correlative search included, relocalization.
// global_correlative_*). Its candidates are re-ranked on the known map (see below); the best
// must be confirmed by the next attempt (the local map keeps growing in between, and the robot
// may have moved) before it is applied. True when localized.
bool Navigator::Impl::LocalizeAttempt() {
  const auto& o = options.relocalization;
  last_localize_attempt = now;
  ++localize_attempts_here;
  if (!reference) return false;
  if (!global_matcher || (localize_spots.empty() && localize_attempts_here == 1)) {
    localization::LocalizerOptions lo = options.localization;
    lo.correlative_below_angles = o.global_correlative_below_angles;
    lo.correlative_max_wall_length_m = o.global_correlative_max_wall_length_m;
    lo.correlative_keep = std::max(lo.correlative_keep, 8);
    lo.correlative_unknown_score = std::clamp(o.global_unknown_wall_score, -1.27, 1.27);
    lo.correlative_free_unknown_score = std::clamp(o.global_unknown_free_score, -1.27, 1.27);
    global_matcher = std::make_unique<localization::MapMatcher>(*reference, lo);
  }
  auto result = MatchGlobal();
  std::optional<Pose2> pose;
  std::string why;
  double confidence = 0.0;
  if (!result) {
    why = result.error().message;
  } else {
    // The candidates re-ranked by the prior that the robot stands where the reference map
    // knows the world: score times the fraction of the local map on known reference cells,
    // times (0.5 + the fraction of its walls that match reference wall segments: a second,
    // segment-based opinion on the point-based score).
    // The best of those that pass the cell check with at least global_min_overlap must beat
    // every other candidate the cell check does not rule out (floor, walls) by the margin.
    const mapping::OccupancyGrid local_grid = local.ToOccupancyGrid();
    const std::size_t n = std::min<std::size_t>(result->candidates.size(), 8);
    std::vector<Consistency> checks(n);
    std::vector<double> key(n);
    std::optional<std::size_t> best;
    int passing = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto& cand = result->candidates[i];
      checks[i] = CheckConsistency(local_grid, cand.T_global_local);
      key[i] = std::max(0.0, cand.score) * checks[i].overlap * (0.5 + cand.matched_fraction);
      const bool ok = checks[i].Passes() && checks[i].overlap >= o.global_min_overlap;
      passing += ok;
      if (ok && (!best || key[i] > key[*best])) best = i;
    }
    double runner_up = 0.0;
    if (best) {
      for (std::size_t i = 0; i < n; ++i)
        if (i != *best && checks[i].free >= 0.95 && checks[i].walls >= 0.65)
          runner_up = std::max(runner_up, key[i]);
      const double margin = key[*best] > 0 ? 1.0 - runner_up / key[*best] : 0.0;
      if (margin >= o.global_min_confidence) {
        pose = result->candidates[*best].T_global_local;
        confidence = margin;
      }
      const Consistency& c = checks[*best];
      why = fmt::format(
          "{}; best candidate on the known map: #{} of {} ({} pass), overlap {:.0f}%, floor "
          "{:.0f}%, walls {:.0f}%, margin {:.2f} over the next not ruled out (need {:.2f})",
          localization::ToString(result->status), *best + 1, n, passing, 100 * c.overlap,
          100 * c.free, 100 * c.walls, margin, o.global_min_confidence);
    } else {
      const Consistency c = n > 0 ? checks[0] : Consistency{};
      why = fmt::format(
          "{} ({}); no candidate passes the cell check (best: overlap {:.0f}%, floor {:.0f}%, "
          "walls {:.0f}%)",
          localization::ToString(result->status), result->reason, 100 * c.overlap, 100 * c.free,
          100 * c.walls);
    }
  }
  last_localize_reason = why;
  if (!pose) {
    confirmations = 0;
    SetStatus("localizing: " + why);
    return false;
  }
  const Pose2 delta = Inverse(last_candidate) * *pose;
  const bool agrees =
      confirmations > 0 && Norm(delta.translation()) < 0.3 && std::abs(delta.yaw_rad) < 0.1;
  confirmations = agrees ? confirmations + 1 : 1;
  last_candidate = *pose;
  SetStatus(fmt::format("localizing: candidate ({:.2f}, {:.2f}, {:.0f} deg); {}", pose->x, pose->y,
                        RadToDeg(pose->yaw_rad), why));
  if (confirmations < o.global_confirmations) return false;
  ApplyCorrection(*pose * T_local_odom);
  st.localization_confidence = confidence;
  st.localized = true;
  last_track = now;
  st.mode = st.resume_mode;
  if (Moving(st.mode)) {
    StartGoal(st.mode);
  } else {
    SetStatus("localized");
  }
  return true;
}

// Where to look next when the matches at this spot failed: the direction (odom frame) with
// the longest run of free space in the local map for the robot's whole width, preferring
// ends away from the spots already turned at; the distance to drive (<= global_move_m).
std::optional<std::pair<double, double>> Navigator::Impl::ChooseLocalizeMove() const {
  const auto& o = options.relocalization;
  const Pose2 T_local_base = T_local_odom * st.T_odom_base;
  const Point2 p = T_local_base.translation();
  const double step = options.mapping.grid.resolution_m;
  const double clearance = options.robot_width_m / 2 + options.safety_margin_m + 0.15;
  const double max_run = o.global_move_m + clearance;
  std::optional<std::pair<double, double>> best;
  double best_score = -detail::kInf;
  for (int k = 0; k < 36; ++k) {
    const double a = 2 * kPi * k / 36;
    const Point2 dir{std::cos(a), std::sin(a)};
    const Point2 side{-dir.y, dir.x};
    double run = max_run;
    for (double off : {-options.robot_width_m / 2, 0.0, options.robot_width_m / 2}) {
      // The camera does not see the floor right around the robot: unknown cells there are
      // taken as free (the body stands on them).
      double r = 0.0;
      while (r < run) {
        const mapping::CellState s = local.StateAt(p + off * side + (r + step) * dir);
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
    for (Point2 v : localize_spots) novelty = std::min(novelty, Distance(v, end));
    const double score = novelty + 0.5 * drive;
    if (score > best_score) {
      best_score = score;
      best = std::make_pair(a - T_local_odom.yaw_rad, drive);
    }
  }
  return best;
}

// The kidnapped robot's local-map procedure: turn a full circle in place (the local map then
// holds everything in view), then match every global_attempt_period_s while it keeps turning;
// after global_spot_attempts failed matches it turns toward free space of its local map,
// drives there (at most global_move_m, sonar permitting) and turns a full circle again. The
// local map keeps everything seen since the kidnapping. kFailed after global_timeout_s.
VelocityCommand Navigator::Impl::LocalizeStep() {
  const auto& o = options.relocalization;
  if (Seconds(now, localize_start) > o.global_timeout_s) {
    st.mode = st.resume_mode;
    Fail(fmt::format("not localized within {:.0f} s (last match: {})", o.global_timeout_s,
                     last_localize_reason.empty() ? "none" : last_localize_reason));
    return {};
  }
  const double rate = o.global_turn_radps;
  switch (localize_phase) {
    case LocalizePhase::kTurn: {
      if (localize_turned < 2.0 * kPi + 0.2) {
        if (localize_attempts_here == 0)
          SetStatus(fmt::format("localizing: turning in place to build a local map ({:.0f} deg)",
                                RadToDeg(localize_turned)));
        return {0.0, rate};
      }
      if (localize_attempts_here == 0 ||
          Seconds(now, last_localize_attempt) >= o.global_attempt_period_s) {
        if (LocalizeAttempt()) return {};
      }
      if (localize_attempts_here >= o.global_spot_attempts && o.global_move_m > 0) {
        localize_spots.push_back((T_local_odom * st.T_odom_base).translation());
        if (const auto move = ChooseLocalizeMove()) {
          localize_move_yaw = move->first;
          localize_move_m = move->second;
          localize_phase = LocalizePhase::kFace;
        } else {
          localize_turned = 0.0;  // nowhere to go: another turn here, then match again
          localize_attempts_here = 0;
        }
      }
      return {0.0, rate};
    }
    case LocalizePhase::kFace: {
      const double err = AngleDifference(localize_move_yaw, st.T_odom_base.yaw_rad);
      if (std::abs(err) < 0.1) {
        localize_phase = LocalizePhase::kMove;
        localize_moved = 0.0;
        SetStatus(fmt::format("localizing: moving {:.1f} m into free space", localize_move_m));
        return {};
      }
      return {0.0, std::clamp(1.5 * err, -rate, rate)};
    }
    case LocalizePhase::kMove: {
      const double limit =
          ForwardSpeedLimit(safety.front_clearance_m, st.command.linear_mps, 0.25, options.safety);
      if (limit <= 0.05 || localize_moved >= localize_move_m) {
        localize_phase = LocalizePhase::kTurn;
        localize_turned = 0.0;
        localize_attempts_here = 0;
        return {};
      }
      return {limit, 0.0};
    }
  }
  return {};
}

Expected<localization::LocalizationResult> Navigator::Impl::MatchLocal(bool global) {
  if (!matcher) return MakeError(ErrorCode::kNotLocalized, "no reference map");
  const mapping::OccupancyGrid local_grid = local.ToOccupancyGrid();
  if (local_grid.width() == 0) return MakeError(ErrorCode::kNotLocalized, "local map is empty");
  const auto t0 = std::chrono::steady_clock::now();
  auto result = global ? matcher->Match(local_grid)
                       : matcher->MatchNear(local_grid, st.T_map_odom * Inverse(T_local_odom),
                                            options.relocalization.search_radius_m,
                                            options.relocalization.search_yaw_rad);
  st.timings.localize_ms = detail::MsSince(t0);
  return result;
}

Expected<localization::LocalizationResult> Navigator::Impl::MatchGlobal() {
  const mapping::OccupancyGrid local_grid = local.ToOccupancyGrid();
  if (local_grid.width() == 0) return MakeError(ErrorCode::kNotLocalized, "local map is empty");
  const auto t0 = std::chrono::steady_clock::now();
  auto result = global_matcher->Match(local_grid);
  st.timings.localize_ms = detail::MsSince(t0);
  return result;
}

void Navigator::Impl::TrackStep() {
  const auto& o = options.relocalization;
  if (!matcher || !o.tracking || !st.localized) return;
  if (Seconds(now, last_track) < o.period_s) return;
  last_track = now;
  if (local_travel < 0.3 * o.local_map_travel_m) return;
  auto result = MatchLocal(/*global=*/false);
  if (result && result->status == localization::LocalizationResult::kLocalized &&
      result->confidence >= o.min_confidence) {
    const Pose2 T_map_odom = result->T_global_local * T_local_odom;
    const Pose2 delta = Inverse(st.T_map_odom) * T_map_odom;
    const Point2 moved_base =
        (T_map_odom * st.T_odom_base).translation() - st.T_map_base.translation();
    if (Norm(moved_base) <= o.max_correction_m && std::abs(delta.yaw_rad) < o.search_yaw_rad) {
      ApplyCorrection(T_map_odom);
      st.localization_confidence = result->confidence;
      replan_requested = follower.HasPath();
    }
  }
  if (local_travel > o.local_map_travel_m) {
    local = mapping::VoteGrid(options.mapping.grid);
    local_travel = 0.0;
  }
}

}  // namespace floornav::nav
