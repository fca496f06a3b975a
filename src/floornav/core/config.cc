#include "floornav/core/config.h"

#include <charconv>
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

Expected<ConfigTree> LoadConfigTree(const std::optional<std::string>& file,
                                    const std::vector<std::string>& sets) {
  ConfigTree tree;
  if (file) {
    auto loaded = LoadYamlFile(*file);
    if (!loaded) return tl::unexpected(loaded.error());
    if (!loaded->IsNull()) tree.root = *loaded;
    tree.source = *file;
  }
  for (const auto& s : sets) {
    if (auto ok = ApplySet(tree.root, s); !ok) return tl::unexpected(ok.error());
  }
  return tree;
}

namespace {

std::vector<std::string> SplitPath(std::string_view dotted_path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = dotted_path.find('.', start);
    parts.emplace_back(
        dotted_path.substr(start, dot == std::string_view::npos ? dot : dot - start));
    if (dot == std::string_view::npos) return parts;
    start = dot + 1;
  }
}

template <class T>
std::string ToChars(T value, std::chars_format format) {
  char buffer[512];  // the fixed form of the largest double has 309 digits
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, format);
  return std::string(buffer, result.ptr);
}

// The shortest digits that read back to `value`, written as a person would: fixed
// ("0.0001", "0.00025", "3") unless the scientific form ("1e-05", "1e+20") is shorter by two
// characters or more.
template <class T>
std::string Shortest(T value) {
  const std::string fixed = ToChars(value, std::chars_format::fixed);
  const std::string scientific = ToChars(value, std::chars_format::scientific);
  return fixed.size() <= scientific.size() + 1 ? fixed : scientific;
}

}  // namespace

YAML::Node FindKey(const YAML::Node& root, std::string_view dotted_path) {
  YAML::Node current;
  current.reset(root);
  for (const std::string& part : SplitPath(dotted_path)) {
    if (!current.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& parent = current;
    const YAML::Node child = parent[part];
    if (!child.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    current.reset(child);
  }
  return current;
}

void RemoveKey(YAML::Node& root, std::string_view dotted_path) {
  const std::vector<std::string> parts = SplitPath(dotted_path);
  YAML::Node current;
  current.reset(root);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!current.IsMap()) return;
    const YAML::Node& parent = current;
    const YAML::Node child = parent[parts[i]];
    if (!child.IsDefined()) return;
    current.reset(child);
  }
  if (current.IsMap()) current.remove(parts.back());
}

std::string ShortestNumber(double value) { return Shortest(value); }
std::string ShortestNumber(float value) { return Shortest(value); }

std::string DumpYaml(const YAML::Node& node) {
  YAML::Emitter out;
  out << node;
  return std::string(out.c_str()) + "\n";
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
