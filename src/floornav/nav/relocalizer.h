// Relocalization (DESIGN §5, §6): the reference map, the local map of recent travel (odom
// frame), the periodic tracking match near the current map->odom estimate while driving, and
// the kidnapped robot's procedure: turn in place, match the local map globally, confirm, move on
// to another spot. It proposes corrections of T_map_odom; the navigator applies them.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/localization/map_matcher.h"
#include "floornav/mapping/frame_pipeline.h"
#include "floornav/mapping/occupancy_grid.h"
#include "floornav/mapping/vote_grid.h"
#include "floornav/nav/pose_corrector.h"
#include "floornav/nav/sonar_safety.h"
#include "floornav/nav/types.h"
#include "floornav/robot/robot_base.h"

namespace floornav::nav {

struct RelocalizationOptions {
  bool tracking = true;             // periodic map->odom correction when a reference is set
  double period_s = 8.0;            // time between two tracking matches
  double local_map_travel_m = 6.0;  // the local map keeps about this much of recent travel
  double search_radius_m = 1.0;     // tracking: hypotheses this close to the current estimate
  double search_yaw_rad = 0.35;
  double min_confidence = 0.15;   // weaker matches are not applied
  double max_correction_m = 0.8;  // tracking corrections larger than this are refused
  // Tracking in a corridor: the local map's walls constrain the position only across their
  // directions (information sum over segments of length x normal normal^T). When its weaker
  // eigenvalue is below this fraction of the stronger one, the correction's component along
  // the weak direction (the corridor's axis, where any shift matches) is dropped; 0 = off
  // (every correction applied as matched).
  double track_min_constraint_ratio = 0.25;
  // Global localization (unknown start):
  double global_turn_radps = 0.5;        // rotation rate while building the local map
  double global_attempt_period_s = 2.5;  // time between two global matches
  double global_min_confidence = 0.2;
  int global_confirmations = 2;     // consecutive agreeing matches needed
  int global_spot_attempts = 3;     // failed matches after a full turn before moving on
  double global_move_m = 1.0;       // between full turns, drive this far into free space
  double global_timeout_s = 150.0;  // then kFailed
  // The kidnapped robot's global matches use the localization options with these two changed:
  // the correlative search also for local maps with fewer angles than this and at most this
  // much wall (one turn in a room gives few corners; the defaults keep it for real-map use).
  // A candidate must put at least this much of the local map on cells the reference knows.
  double global_min_overlap = 0.7;
  int global_correlative_below_angles = 1000;
  double global_correlative_max_wall_length_m = 1000.0;
  // ... and local walls / floor landing in unknown reference space score this (the robot
  // stands where the reference knows the world: poses that lay the local map outside the
  // building rank lower).
  double global_unknown_wall_score = -0.3;
  double global_unknown_free_score = -0.1;
  // A robot that relocalizes from its own estimate (Navigator::RelocalizeFromEstimate: lost
  // after a failed goal, not carried) accepts a candidate only when it agrees with that
  // estimate within the drift the travel since the last trusted fix allows (estimate_base_m +
  // estimate_drift_per_m per metre, and as much in heading, estimate_yaw_rad +
  // estimate_yaw_drift_per_m per metre) and its sonar: at most sonar_max_contradicted of the
  // echoes may reach more than sonar_tolerance_m past an obstacle the reference map holds on
  // the beam's axis (shorter echoes are people or clutter the map lacks, not evidence). A
  // candidate ruled out this way competes with no other (the margin is over the rest). Off:
  // the global procedure as for a kidnapped robot.
  bool estimate_check = true;
  double estimate_base_m = 1.0;
  double estimate_drift_per_m = 0.05;
  double estimate_yaw_rad = 0.35;
  double estimate_yaw_drift_per_m = 0.01;
  double sonar_tolerance_m = 0.3;
  double sonar_max_contradicted = 0.25;
};
Expected<void> Validate(const RelocalizationOptions& o);

template <class V>
void VisitFields(RelocalizationOptions& o, V& v) {
  v("tracking", o.tracking);
  v("period_s", o.period_s);
  v("local_map_travel_m", o.local_map_travel_m);
  v("search_radius_m", o.search_radius_m);
  v("search_yaw_rad", o.search_yaw_rad);
  v("min_confidence", o.min_confidence);
  v("max_correction_m", o.max_correction_m);
  v("track_min_constraint_ratio", o.track_min_constraint_ratio);
  v("global_turn_radps", o.global_turn_radps);
  v("global_attempt_period_s", o.global_attempt_period_s);
  v("global_min_confidence", o.global_min_confidence);
  v("global_confirmations", o.global_confirmations);
  v("global_spot_attempts", o.global_spot_attempts);
  v("global_move_m", o.global_move_m);
  v("global_timeout_s", o.global_timeout_s);
  v("global_min_overlap", o.global_min_overlap);
  v("global_correlative_below_angles", o.global_correlative_below_angles);
  v("global_correlative_max_wall_length_m", o.global_correlative_max_wall_length_m);
  v("global_unknown_wall_score", o.global_unknown_wall_score);
  v("global_unknown_free_score", o.global_unknown_free_score);
  v("estimate_check", o.estimate_check);
  v("estimate_base_m", o.estimate_base_m);
  v("estimate_drift_per_m", o.estimate_drift_per_m);
  v("estimate_yaw_rad", o.estimate_yaw_rad);
  v("estimate_yaw_drift_per_m", o.estimate_yaw_drift_per_m);
  v("sonar_tolerance_m", o.sonar_tolerance_m);
  v("sonar_max_contradicted", o.sonar_max_contradicted);
}

// A correction of T_map_odom the relocalizer proposes.
struct MapCorrection {
  Pose2 T_map_odom;
  double confidence = 0.0;
};

// One cycle of the kidnapped robot's procedure.
struct LocalizeTick {
  enum class Outcome { kContinue, kLocalized, kTimedOut };
  Outcome outcome = Outcome::kContinue;
  VelocityCommand command;
  MapCorrection correction;  // kLocalized
  std::string status;        // the operator's line (empty: unchanged)
};

// The local map placed at a candidate pose, checked cell by cell against the reference map,
// independently of the matcher's wall segments: local floor must not land inside reference
// obstacles, local obstacles must land near reference obstacles, and a good part of the local
// map must land where the reference knows anything at all.
struct Consistency {
  double overlap = 0.0;  // fraction of local known cells on known reference cells
  double free = 0.0;     // local free cells not inside a reference obstacle
  double walls = 0.0;    // local obstacle cells within 0.15 m of a reference obstacle
  bool Passes() const { return overlap >= 0.45 && free >= 0.95 && walls >= 0.65; }
};
Consistency CheckConsistency(const mapping::OccupancyGrid& reference,
                             const mapping::OccupancyGrid& local_grid, const Pose2& T_map_local);

// The unit direction along which walls `segments` do not constrain a position (a corridor's
// axis): the weaker eigenvector of sum(length * n n^T) over the segments' unit normals n, when
// its eigenvalue is below `min_ratio` times the stronger one; none when the walls constrain
// both directions (or there are none).
std::optional<Point2> WeakDirection(const std::vector<localization::Segment>& segments,
                                    double min_ratio);
// `corrected` (a new T_map_odom) with the robot's shift along the unit `axis` taken back out:
// the base keeps the corrected heading and only the shift across the axis.
Pose2 WithoutShiftAlong(Point2 axis, const PoseFrames& pose, const Pose2& corrected);

// What a robot that relocalizes from its own estimate believed: its map->odom correction, and
// how far it drove since the last fix it trusts (the operator's pose, an accepted
// relocalization).
struct EstimatePrior {
  Pose2 T_map_odom;
  double travel_since_fix_m = 0.0;
};

// Whether `candidate` (map frame) lies within the drift the options allow after `travel_m` of
// driving from `estimate` (RelocalizationOptions::estimate_*).
bool AgreesWithEstimate(const RelocalizationOptions& o, const Pose2& candidate,
                        const Pose2& estimate, double travel_m);

// The sonar scan against a map at a pose: of the echoes whose beam axis meets an obstacle of
// `map` within the sonar's range (`rays`), those that reach more than tolerance_m past it
// (`contradicted`: the sonar sees through a mapped wall). Unknown cells are looked through.
struct SonarCheck {
  int rays = 0;
  int contradicted = 0;
  double ContradictedFraction() const { return rays > 0 ? double(contradicted) / rays : 0.0; }
};
SonarCheck CheckSonar(const mapping::OccupancyGrid& map,
                      const std::vector<robot::SonarTransducer>& layout,
                      const robot::SonarScan& scan, const Pose2& T_map_base, double tolerance_m);

class Relocalizer {
 public:
  // `robot_width_m`, `safety_margin_m`: the room the robot needs to move to another spot.
  // `sonar_layout`: the transducers of the scans OnSonar() gets (the estimate check's).
  Relocalizer(const RelocalizationOptions& options, const localization::LocalizerOptions& matcher,
              const mapping::VoteGridOptions& grid, const SafetyOptions& safety,
              double robot_width_m, double safety_margin_m,
              std::vector<robot::SonarTransducer> sonar_layout = {});

  // The map to localize against; the local map restarts, the next tracking match is due a
  // period after `now`.
  void SetReference(mapping::OccupancyGrid reference, Timestamp now);
  const mapping::OccupancyGrid* reference() const { return reference_ ? &*reference_ : nullptr; }
  const mapping::VoteGrid& local() const { return local_; }
  // Integrates a frame into the local map (seen from T_local_base; only with a reference).
  void IntegrateFrame(const mapping::FramePipeline& pipeline, const cv::Mat& mask,
                      const Pose2& T_local_base);
  // The odometry moved `distance_m` and turned `turn_rad` (absolute) this cycle.
  void AddMotion(double distance_m, double turn_rad);
  // The latest sonar scan (the estimate check compares it with the reference map).
  void OnSonar(const robot::SonarScan& scan) { last_scan_ = scan; }

  // One global match of the local map against the reference (kNotLocalized without one, or
  // with an empty local map). `ms`: how long the match took.
  Expected<localization::LocalizationResult> MatchGlobally(double& ms) const;
  // The tracking match, every period_s of driving once the local map holds enough travel: a
  // confident match near `pose` within max_correction_m and search_yaw_rad.
  std::optional<MapCorrection> Track(Timestamp now, const PoseFrames& pose, double& ms);

  // The kidnapped robot: forgets the local map and starts turning at `now`. With `prior` (and
  // options.estimate_check), a candidate must also agree with that estimate and the sonar.
  void StartGlobal(Timestamp now, std::optional<EstimatePrior> prior = std::nullopt);
  // One cycle of the procedure: turn a full circle in place (the local map then holds
  // everything in view), then match every global_attempt_period_s while it keeps turning; after
  // global_spot_attempts failed matches turn toward free space of the local map, drive there (at
  // most global_move_m, sonar permitting) and turn a full circle again. kTimedOut after
  // global_timeout_s. `front_clearance_m`: the sonar's; `last_linear_mps`: the last command's.
  LocalizeTick Step(Timestamp now, const PoseFrames& pose, double front_clearance_m,
                    double last_linear_mps, double& ms);
  // The last global match's outcome (for the failure message); empty before any.
  const std::string& last_reason() const { return last_reason_; }

 private:
  enum class Phase { kTurn, kFace, kMove };
  struct Attempt {
    std::optional<Pose2> pose;
    double confidence = 0.0;
    std::string why;
  };

  LocalizeTick TurnStep(Timestamp now, const PoseFrames& pose, double& ms);
  LocalizeTick TryMatch(Timestamp now, const PoseFrames& pose, double& ms);
  Attempt RankCandidates(const localization::LocalizationResult& result,
                         const PoseFrames& pose) const;
  // Why the estimate check rules out a candidate placing the local map at T_map_local (empty:
  // it does not, or there is no prior).
  std::string RuledOutByEstimate(const Pose2& T_map_local, const PoseFrames& pose) const;
  void BuildGlobalMatcher();
  std::optional<std::pair<double, double>> ChooseMove(const PoseFrames& pose) const;

  RelocalizationOptions options_;
  localization::LocalizerOptions matcher_options_;
  mapping::VoteGridOptions grid_options_;
  SafetyOptions safety_;
  double robot_width_m_;
  double safety_margin_m_;
  std::vector<robot::SonarTransducer> sonar_layout_;
  std::optional<robot::SonarScan> last_scan_;
  std::optional<mapping::OccupancyGrid> reference_;
  std::unique_ptr<localization::MapMatcher> matcher_;
  // The kidnapped robot's matcher (global_correlative_*), built at the first match after
  // StartGlobal.
  std::unique_ptr<localization::MapMatcher> global_matcher_;
  mapping::VoteGrid local_;  // odom frame, recent travel
  double local_travel_ = 0.0;
  Timestamp last_track_{0};
  // The kidnapped robot's procedure.
  Phase phase_ = Phase::kTurn;
  Timestamp start_{0};
  Timestamp last_attempt_{0};
  double turned_ = 0.0;
  double moved_ = 0.0;
  std::optional<EstimatePrior> prior_;
  double global_travel_ = 0.0;  // since StartGlobal
  int attempts_here_ = 0;       // matches since the last full turn began
  std::vector<Point2> spots_;   // where it turned (local map frame)
  double move_yaw_ = 0.0;       // odom frame
  double move_m_ = 0.0;
  int confirmations_ = 0;
  std::string last_reason_;
  Pose2 last_candidate_;
};

}  // namespace floornav::nav
