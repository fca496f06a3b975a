// JSON text that never throws: nlohmann's dump() throws on a string that is not valid UTF-8 (a
// file name, a robot's announced name, a status line); floornav's reports and streams replace
// such bytes with U+FFFD instead, so a report is always written.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace floornav {

inline std::string JsonText(const nlohmann::json& value, int indent = -1) {
  return value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace floornav
