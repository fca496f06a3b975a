// Sonar readings as votes (DESIGN §3): each transducer's cone is free up to the echo, and the
// arc at the echo range is occupied. Plain ranges and mount poses, so mapping need not know the
// robot module (robot::SonarScan maps onto SonarReadings field by field).
#pragma once

#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping {

struct SonarVoteOptions {
  double beam_width_rad = 0.26;   // full cone angle
  double min_range_m = 0.1;       // echoes nearer are ignored
  double max_range_m = 5.0;       // an echo at or beyond this means "nothing seen"
  double free_limit_m = 3.0;      // free votes only this far (sonar free space is unreliable)
  double arc_thickness_m = 0.05;  // radial thickness of the occupied arc
  int vote_weight = 1;            // multiplies the grid's vote_free / vote_occupied
  // false: the sonar only clears (free votes inside the cone, no occupied arc at the echo),
  // stopping free_gap_m short of the echo's arc.
  bool vote_echo = true;
  double free_gap_m = 0.0;
};

template <class V>
void VisitFields(SonarVoteOptions& o, V& v) {
  v("beam_width_rad", o.beam_width_rad);
  v("min_range_m", o.min_range_m);
  v("max_range_m", o.max_range_m);
  v("free_limit_m", o.free_limit_m);
  v("arc_thickness_m", o.arc_thickness_m);
  v("vote_weight", o.vote_weight);
  v("vote_echo", o.vote_echo);
  v("free_gap_m", o.free_gap_m);
}

Expected<void> Validate(const SonarVoteOptions& options);

struct SonarReading {
  Pose2 T_base_sonar;  // mount pose; the beam points along +x
  double range_m = 0;  // echo distance; >= max_range_m or non-finite: no echo
};

struct SonarVoteStats {
  int free_cells = 0;
  int occupied_cells = 0;
};

// Votes each reading into the grid. kInvalidArgument (nothing voted) for a non-finite pose or
// mount pose; non-finite ranges are treated as "no echo".
Expected<SonarVoteStats> IntegrateSonar(const std::vector<SonarReading>& readings,
                                        const Pose2& T_map_base, const SonarVoteOptions& options,
                                        VoteGrid& grid);

}  // namespace floornav::mapping
