#include "floornav/eval/splits.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <set>

#include "floornav/core/check.h"
#include "floornav/core/file_util.h"

#ifndef FLOORNAV_SPLITS_FILE
#define FLOORNAV_SPLITS_FILE "eval/splits.yaml"
#endif

namespace floornav::eval {
namespace {

struct Reader {
  std::string source;

  tl::unexpected<Error> Fail(const std::string& field, const std::string& what) const {
    return MakeError(ErrorCode::kConfig, "{}: {}: {}", source, field, what);
  }

  // Every key of `node` must be in `allowed`.
  Expected<void> OnlyKeys(const YAML::Node& node, const std::string& field,
                          std::initializer_list<const char*> allowed) const {
    if (!node.IsMap()) return Fail(field, "expected a mapping");
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        return Fail(field, "unknown key '" + key + "'");
      }
    }
    return {};
  }

  Expected<YAML::Node> Required(const YAML::Node& node, const char* key,
                                const std::string& field) const {
    const YAML::Node child = node[key];
    if (!child) return Fail(field, std::string("missing '") + key + "'");
    return child;
  }

  Expected<std::uint64_t> Number(const std::string& text, const std::string& field) const {
    std::uint64_t value = 0;
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, value);
    if (ec != std::errc() || ptr != end || text.empty()) {
      return Fail(field, "'" + text + "' is not a non-negative integer");
    }
    return value;
  }

  // A list of numbers and "a-b" ranges, expanded in order.
  Expected<std::vector<int>> Numbers(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence()) return Fail(field, "expected a list of numbers and ranges like 1-10");
    std::vector<int> out;
    for (const auto& item : node) {
      const std::string text = item.as<std::string>();
      const auto dash = text.find('-');
      auto first = Number(text.substr(0, dash), field);
      if (!first) return tl::unexpected(first.error());
      std::uint64_t last = *first;
      if (dash != std::string::npos) {
        auto l = Number(text.substr(dash + 1), field);
        if (!l) return tl::unexpected(l.error());
        last = *l;
      }
      if (last < *first) return Fail(field, "range '" + text + "' runs backwards");
      for (std::uint64_t v = *first; v <= last; ++v) out.push_back(static_cast<int>(v));
    }
    return out;
  }

  Expected<std::vector<std::string>> Names(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence()) return Fail(field, "expected a list of names");
    std::vector<std::string> out;
    for (const auto& item : node) {
      if (!item.IsScalar()) return Fail(field, "expected a list of names");
      out.push_back(item.as<std::string>());
    }
    return out;
  }

  // {tune: [...], validation: [...]} with no item on both sides.
  template <class T, class ParseList>
  Expected<SplitHalves<T>> Halves(const YAML::Node& node, const std::string& field,
                                  ParseList parse) const {
    if (auto ok = OnlyKeys(node, field, {"tune", "validation"}); !ok) {
      return tl::unexpected(ok.error());
    }
    SplitHalves<T> out;
    for (const char* half : kSplitNames) {
      auto child = Required(node, half, field);
      if (!child) return tl::unexpected(child.error());
      auto items = parse(*child, field + "." + half);
      if (!items) return tl::unexpected(items.error());
      (std::string(half) == "tune" ? out.tune : out.validation) = std::move(*items);
    }
    const std::set<T> tune(out.tune.begin(), out.tune.end());
    for (const auto& v : out.validation) {
      if (tune.count(v)) return Fail(field, fmt::format("'{}' is in both tune and validation", v));
    }
    return out;
  }

  Expected<SeedRange> Seeds(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence() || node.size() != 2) return Fail(field, "expected [first, last]");
    auto first = Number(node[0].as<std::string>(), field);
    auto last = Number(node[1].as<std::string>(), field);
    if (!first) return tl::unexpected(first.error());
    if (!last) return tl::unexpected(last.error());
    if (*last < *first) return Fail(field, "range runs backwards");
    return SeedRange{*first, *last};
  }

  Expected<Splits> Read(const YAML::Node& root) const {
    if (auto ok = OnlyKeys(root, "(top level)",
                           {"hospital_floor", "maps", "logs", "moving_ai", "seeds", "worlds"});
        !ok) {
      return tl::unexpected(ok.error());
    }
    auto numbers = [this](const YAML::Node& n, const std::string& f) { return Numbers(n, f); };
    auto names = [this](const YAML::Node& n, const std::string& f) { return Names(n, f); };
    Splits s;
    s.source = source;
    for (const char* key : {"hospital_floor", "maps", "logs", "moving_ai", "seeds", "worlds"}) {
      if (!root[key]) return Fail(key, "missing");
    }
    auto floor = Halves<int>(root["hospital_floor"], "hospital_floor", numbers);
    if (!floor) return tl::unexpected(floor.error());
    s.hospital_floor = std::move(*floor);
    auto maps = Halves<std::string>(root["maps"], "maps", names);
    if (!maps) return tl::unexpected(maps.error());
    s.maps = std::move(*maps);
    auto moving_ai = Halves<std::string>(root["moving_ai"], "moving_ai", names);
    if (!moving_ai) return tl::unexpected(moving_ai.error());
    s.moving_ai = std::move(*moving_ai);
    auto worlds = Halves<std::string>(root["worlds"], "worlds", names);
    if (!worlds) return tl::unexpected(worlds.error());
    s.worlds = std::move(*worlds);
    if (!root["logs"].IsMap()) return Fail("logs", "expected a mapping of log names");
    for (const auto& kv : root["logs"]) {
      const std::string name = kv.first.as<std::string>();
      auto scalar = [this](const YAML::Node& n,
                           const std::string& f) -> Expected<std::vector<std::string>> {
        if (!n.IsScalar()) return Fail(f, "expected first_half or second_half");
        const std::string v = n.as<std::string>();
        if (v != "first_half" && v != "second_half") {
          return Fail(f, "'" + v + "': expected first_half or second_half");
        }
        return std::vector<std::string>{v};
      };
      auto halves = Halves<std::string>(kv.second, "logs." + name, scalar);
      if (!halves) return tl::unexpected(halves.error());
      s.logs[name] = std::move(*halves);
    }
    const YAML::Node seeds = root["seeds"];
    if (auto ok = OnlyKeys(seeds, "seeds", {"tune", "validation"}); !ok) {
      return tl::unexpected(ok.error());
    }
    for (const char* half : kSplitNames) {
      auto child = Required(seeds, half, "seeds");
      if (!child) return tl::unexpected(child.error());
      auto range = Seeds(*child, std::string("seeds.") + half);
      if (!range) return tl::unexpected(range.error());
      (std::string(half) == "tune" ? s.tune_seeds : s.validation_seeds) = *range;
    }
    if (s.tune_seeds.last >= s.validation_seeds.first &&
        s.validation_seeds.last >= s.tune_seeds.first) {
      return Fail("seeds", "tune and validation ranges overlap");
    }
    return s;
  }
};

}  // namespace

template <class T>
const std::vector<T>& SplitHalves<T>::Get(const std::string& split) const {
  FLOORNAV_CHECK(split == "tune" || split == "validation");
  return split == "tune" ? tune : validation;
}
template struct SplitHalves<int>;
template struct SplitHalves<std::string>;

const SeedRange& Splits::Seeds(const std::string& split) const {
  FLOORNAV_CHECK(split == "tune" || split == "validation");
  return split == "tune" ? tune_seeds : validation_seeds;
}

std::string DefaultSplitsPath() { return FLOORNAV_SPLITS_FILE; }

Expected<Splits> ParseSplits(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return MakeError(ErrorCode::kParse, "{}: {}", source, e.what());
  }
  try {
    return Reader{source}.Read(root);
  } catch (const YAML::Exception& e) {
    return MakeError(ErrorCode::kParse, "{}: {}", source, e.what());
  }
}

Expected<Splits> LoadSplits(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return tl::unexpected(text.error());
  return ParseSplits(*text, path);
}

}  // namespace floornav::eval
