// The mapping section of floornav's configuration (app/config.h holds one such section per
// module).
#pragma once

#include "floornav/mapping/frame_integrator.h"
#include "floornav/mapping/sonar_votes.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav::mapping {

struct MappingOptions {
  VoteGridOptions grid;
  FrameIntegratorOptions frame;
  SonarVoteOptions sonar;
  bool use_sonar = false;  // add sonar votes when the source has sonar
};

template <class V>
void VisitFields(MappingOptions& o, V& v) {
  v("grid", o.grid);
  v("frame", o.frame);
  v("sonar", o.sonar);
  v("use_sonar", o.use_sonar);
}

}  // namespace floornav::mapping
