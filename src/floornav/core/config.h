// Options are plain structs with in-class defaults. Each declares its fields once, in a
// VisitFields function found by argument-dependent lookup:
//
//   struct GridOptions { double resolution_m = 0.05; int max_vote = 8; };
//   template <class V> void VisitFields(GridOptions& o, V& v) {
//     v("resolution_m", o.resolution_m);
//     v("max_vote", o.max_vote);
//   }
//   Expected<void> Validate(const GridOptions& o);   // optional, called after loading
//
// From that one list come the YAML loader (unknown or mistyped keys rejected with the key's
// path and line), the `--set key.path=value` overrides and `floornav print-config`. Numbers
// are written in their shortest form that reads back to the same value (`0.05`, not
// `0.050000000000000003`), so a dump loads back exactly.
// Supported field types: bool, integers, double, float, std::string, Point2, Pose2,
// std::optional<T>, std::vector<T> and nested configurable structs.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <concepts>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::config {

namespace detail {
struct ProbeVisitor {
  template <class T>
  void operator()(const char*, T&) {}
};
}  // namespace detail

template <class T>
concept Configurable = std::is_class_v<T> && requires(T& t, detail::ProbeVisitor& v) {
  VisitFields(t, v);
};

template <class T>
concept Validatable = requires(const T& t) {
  { Validate(t) } -> std::same_as<Expected<void>>;
};

// Reads a YAML file; errors name the file and, for syntax errors, the line.
Expected<YAML::Node> LoadYamlFile(const std::string& path);
// Parses YAML text (for tests and --set values); `source` names it in errors.
Expected<YAML::Node> ParseYaml(const std::string& text, std::string_view source);
// Applies "a.b.c=value" to a YAML tree, creating maps as needed. The value is parsed as YAML,
// so "--set planning.smoothing_m=0.1" and "--set sim.goals=[1,2]" both work.
Expected<void> ApplySet(YAML::Node& root, std::string_view assignment);

// The tree a configuration is decoded from: the file (if any), then the --set overrides.
// `source` names the file (or "--set") in errors.
struct ConfigTree {
  YAML::Node root{YAML::NodeType::Map};
  std::string source = "--set";
};
Expected<ConfigTree> LoadConfigTree(const std::optional<std::string>& file,
                                    const std::vector<std::string>& sets);
// The node at a dotted key path ("sim.drive.wheel_base_m"); an undefined node when any part of
// the path is absent. `root` is not modified.
YAML::Node FindKey(const YAML::Node& root, std::string_view dotted_path);
// Removes the key at a dotted path when it is there (from a tree about to be printed).
void RemoveKey(YAML::Node& root, std::string_view dotted_path);
// A number's shortest text that reads back to the same value ("0.05", "3", "1e-05").
std::string ShortestNumber(double value);
std::string ShortestNumber(float value);

namespace detail {

std::string Where(const YAML::Node& node, std::string_view source);
std::string JoinPath(std::string_view parent, std::string_view key);
std::string Describe(const YAML::Node& node);

template <class T>
Expected<void> Decode(const YAML::Node& node, T& out, const std::string& path,
                      std::string_view source);

template <class T>
tl::unexpected<Error> TypeError(const YAML::Node& node, const std::string& path,
                                std::string_view source, std::string_view expected) {
  return MakeError(ErrorCode::kConfig, "{}{}: expected {}, got {}", Where(node, source), path,
                   expected, Describe(node));
}

template <class T>
Expected<void> DecodeScalar(const YAML::Node& node, T& out, const std::string& path,
                            std::string_view source, std::string_view expected) {
  if (!node.IsScalar()) return TypeError<T>(node, path, source, expected);
  T value{};
  if (!YAML::convert<T>::decode(node, value)) return TypeError<T>(node, path, source, expected);
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value)) {
      return MakeError(ErrorCode::kConfig, "{}{}: must be a finite number, got {}",
                       Where(node, source), path, Describe(node));
    }
  }
  out = value;
  return {};
}

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};
template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};

struct DecodeVisitor {
  const YAML::Node& node;
  const std::string& path;
  std::string_view source;
  std::set<std::string> known;
  Expected<void> status;

  template <class T>
  void operator()(const char* name, T& field) {
    known.insert(name);
    if (!status) return;
    const YAML::Node child = node[name];
    if (!child.IsDefined()) return;
    status = Decode(child, field, JoinPath(path, name), source);
  }
};

template <class T>
Expected<void> DecodeStruct(const YAML::Node& node, T& out, const std::string& path,
                            std::string_view source) {
  if (node.IsNull()) return {};
  if (!node.IsMap()) return TypeError<T>(node, path, source, "a mapping of keys");
  DecodeVisitor visitor{node, path, source, {}, {}};
  VisitFields(out, visitor);
  if (!visitor.status) return visitor.status;
  for (const auto& entry : node) {
    const std::string key = entry.first.Scalar();
    if (!visitor.known.count(key)) {
      std::string valid;
      for (const auto& k : visitor.known) valid += (valid.empty() ? "" : ", ") + k;
      return MakeError(ErrorCode::kConfig, "{}unknown key '{}' (valid keys here: {})",
                       Where(entry.first, source), JoinPath(path, key), valid);
    }
  }
  if constexpr (Validatable<T>) {
    if (auto ok = Validate(out); !ok) {
      return MakeError(ErrorCode::kConfig, "{}{}: {}", Where(node, source),
                       path.empty() ? std::string("config") : path, ok.error().message);
    }
  }
  return {};
}

template <class T>
Expected<void> Decode(const YAML::Node& node, T& out, const std::string& path,
                      std::string_view source) {
  if constexpr (std::is_same_v<T, bool>) {
    return DecodeScalar(node, out, path, source, "true or false");
  } else if constexpr (std::is_integral_v<T>) {
    return DecodeScalar(node, out, path, source, "an integer");
  } else if constexpr (std::is_floating_point_v<T>) {
    return DecodeScalar(node, out, path, source, "a number");
  } else if constexpr (std::is_same_v<T, std::string>) {
    return DecodeScalar(node, out, path, source, "a string");
  } else if constexpr (std::is_same_v<T, Point2>) {
    std::vector<double> v;
    if (auto ok = Decode(node, v, path, source); !ok) return ok;
    if (v.size() != 2) return TypeError<T>(node, path, source, "a point [x, y]");
    out = {v[0], v[1]};
    return {};
  } else if constexpr (std::is_same_v<T, Pose2>) {
    std::vector<double> v;
    if (auto ok = Decode(node, v, path, source); !ok) return ok;
    if (v.size() != 3) return TypeError<T>(node, path, source, "a pose [x, y, yaw_rad]");
    out = {v[0], v[1], v[2]};
    return {};
  } else if constexpr (IsOptional<T>::value) {
    if (node.IsNull()) {
      out.reset();
      return {};
    }
    typename T::value_type value{};
    if (out) value = *out;
    if (auto ok = Decode(node, value, path, source); !ok) return ok;
    out = std::move(value);
    return {};
  } else if constexpr (IsVector<T>::value) {
    if (!node.IsSequence()) return TypeError<T>(node, path, source, "a list");
    T values;
    for (std::size_t i = 0; i < node.size(); ++i) {
      typename T::value_type value{};
      if (auto ok = Decode(node[i], value, path + "[" + std::to_string(i) + "]", source); !ok)
        return ok;
      values.push_back(std::move(value));
    }
    out = std::move(values);
    return {};
  } else {
    static_assert(Configurable<T>, "config field type not supported");
    return DecodeStruct(node, out, path, source);
  }
}

template <class T>
YAML::Node Encode(const T& value);

struct EncodeVisitor {
  YAML::Node node{YAML::NodeType::Map};
  template <class T>
  void operator()(const char* name, T& field) {
    node[name] = Encode(field);
  }
};

template <class T>
YAML::Node Encode(const T& value) {
  if constexpr (std::is_floating_point_v<T>) {
    return YAML::Node(ShortestNumber(value));
  } else if constexpr (std::is_same_v<T, Point2>) {
    YAML::Node n(YAML::NodeType::Sequence);
    n.push_back(Encode(value.x));
    n.push_back(Encode(value.y));
    n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  } else if constexpr (std::is_same_v<T, Pose2>) {
    YAML::Node n(YAML::NodeType::Sequence);
    n.push_back(Encode(value.x));
    n.push_back(Encode(value.y));
    n.push_back(Encode(value.yaw_rad));
    n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  } else if constexpr (IsOptional<T>::value) {
    return value ? Encode(*value) : YAML::Node(YAML::NodeType::Null);
  } else if constexpr (IsVector<T>::value) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (const auto& v : value) n.push_back(Encode(v));
    if constexpr (std::is_arithmetic_v<typename T::value_type>) {
      n.SetStyle(YAML::EmitterStyle::Flow);
    }
    return n;
  } else if constexpr (Configurable<T>) {
    EncodeVisitor visitor;
    VisitFields(const_cast<T&>(value), visitor);
    return visitor.node;
  } else {
    return YAML::Node(value);
  }
}

}  // namespace detail

// Decodes `node` into `out`, keeping defaults for absent keys. `source` (usually the file path)
// prefixes error messages: "office.yaml:12: vision.window_px: expected an integer, got 'ten'".
template <Configurable T>
Expected<void> DecodeYaml(const YAML::Node& node, T& out, std::string_view source) {
  return detail::DecodeStruct(node, out, "", source);
}

template <Configurable T>
Expected<T> DecodeYaml(const YAML::Node& node, std::string_view source) {
  T out{};
  if (auto ok = DecodeYaml(node, out, source); !ok) return tl::unexpected(ok.error());
  return out;
}

// Loads defaults, then the file (if any), then the --set overrides, rejecting unknown keys.
template <Configurable T>
Expected<T> LoadConfig(const std::optional<std::string>& file,
                       const std::vector<std::string>& sets = {}) {
  auto tree = LoadConfigTree(file, sets);
  if (!tree) return tl::unexpected(tree.error());
  return DecodeYaml<T>(tree->root, tree->source);
}

// The YAML tree of `value`, every field included (defaults too).
template <Configurable T>
YAML::Node EncodeYaml(const T& value) {
  return detail::Encode(value);
}
// The YAML text of a tree.
std::string DumpYaml(const YAML::Node& node);
// The YAML text of `value`, every field included (defaults too).
template <Configurable T>
std::string DumpYaml(const T& value) {
  return DumpYaml(EncodeYaml(value));
}

}  // namespace floornav::config
