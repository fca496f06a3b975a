#include "floornav/core/config.h"

#include <filesystem>
#include <fstream>

namespace floornav::config {

Expected<YAML::Node> ParseYaml(const std::string& text, std::string_view source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    return MakeError(ErrorCode::kParse, "{}:{}: YAML syntax error: {}", source, e.mark.line + 1,
                     e.msg);
  }
}

Expected<YAML::Node> LoadYamlFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return MakeError(ErrorCode::kNotFound, "{}: no such file", path);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return MakeError(ErrorCode::kIo, "{}: cannot open for reading", path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseYaml(text, path);
}

Expected<void> ApplySet(YAML::Node& root, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    return MakeError(ErrorCode::kUsage, "--set expects key.path=value, got '{}'", assignment);
  }
  const std::string key(assignment.substr(0, eq));
  const std::string text(assignment.substr(eq + 1));
  auto value = ParseYaml(text, "--set " + key);
  if (!value) return tl::unexpected(value.error());
  if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);
  YAML::Node current;
  current.reset(root);
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
    if (part.empty()) return MakeError(ErrorCode::kUsage, "--set: empty key part in '{}'", key);
    if (dot == std::string::npos) {
      current[part] = *value;
      return {};
    }
    YAML::Node child = current[part];
    if (!child.IsMap()) {
      current[part] = YAML::Node(YAML::NodeType::Map);
      child.reset(current[part]);
    }
    current.reset(child);
    start = dot + 1;
  }
}

namespace detail {

std::string Where(const YAML::Node& node, std::string_view source) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0 || source == "--set") return fmt::format("{}: ", source);
  return fmt::format("{}:{}: ", source, mark.line + 1);
}

std::string JoinPath(std::string_view parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  return fmt::format("{}.{}", parent, key);
}

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return fmt::format("'{}'", node.Scalar());
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Null:
      return "nothing";
    default:
      return "an undefined value";
  }
}

}  // namespace detail
}  // namespace floornav::config
