// One figure a study measured on one split: what was measured, under which conditions, on how
// many items. The suite pairs the tune and validation figures of the same (study, metric,
// conditions) into one row of the results table.
#pragma once

#include <functional>
#include <string>

namespace floornav::eval::studies {

struct Measurement {
  std::string study;       // "vision", "planning", ...
  std::string metric;      // "floor IoU", "mean relative excess", ...
  std::string conditions;  // "profile default, all pixels", "dao/arena2", ...
  double value = 0.0;
  int items = 0;  // photos, queries, images or goals the value is over
};

// Progress lines for people (the app writes them to stderr); empty: none.
using ProgressFn = std::function<void(const std::string& line)>;

}  // namespace floornav::eval::studies
