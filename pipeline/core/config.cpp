#include "core/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "core/files.h"
#include "core/hash.h"
#include "core/options.h"

namespace tbv {
namespace {

// YAML scalars carry no type; read them the way a YAML 1.2 core-schema reader would:
// quoted -> string; true/false -> bool; integers; floats; null/~ -> null; else string.
nlohmann::json scalar_to_json(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  if (node.Tag() == "!") return text;  // quoted
  if (text == "true" || text == "True") return true;
  if (text == "false" || text == "False") return false;
  if (text == "null" || text == "~" || text.empty()) return nullptr;
  try {
    std::size_t used = 0;
    const long long as_int = std::stoll(text, &used, 10);
    if (used == text.size()) return as_int;
  } catch (const std::exception&) {
  }
  try {
    std::size_t used = 0;
    const double as_double = std::stod(text, &used);
    if (used == text.size() && std::isfinite(as_double)) return as_double;
  } catch (const std::exception&) {
  }
  return text;
}

// Configs are a few levels deep; the bound keeps a hostile file from exhausting the stack.
constexpr int kMaxDepth = 64;

nlohmann::json yaml_to_json(const YAML::Node& node, const std::string& origin, int depth = 0) {
  if (depth > kMaxDepth) fail(origin, "nested deeper than {} levels", kMaxDepth);
  switch (node.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined: return nullptr;
    case YAML::NodeType::Scalar: return scalar_to_json(node);
    case YAML::NodeType::Sequence: {
      nlohmann::json array = nlohmann::json::array();
      for (const auto& item : node) array.push_back(yaml_to_json(item, origin, depth + 1));
      return array;
    }
    case YAML::NodeType::Map: {
      nlohmann::json object = nlohmann::json::object();
      for (const auto& kv : node) {
        const std::string key = kv.first.as<std::string>();
        if (object.contains(key)) fail(origin, "key '{}' appears twice", key);
        object[key] = yaml_to_json(kv.second, origin, depth + 1);
      }
      return object;
    }
  }
  return nullptr;
}

std::vector<std::string> split_key(std::string_view dotted) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (start <= dotted.size()) {
    const std::size_t dot = dotted.find('.', start);
    const std::size_t end = dot == std::string_view::npos ? dotted.size() : dot;
    parts.emplace_back(dotted.substr(start, end - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return parts;
}

}  // namespace

namespace {

/// Values of `overrides` replace those of `base`, object by object (lists are replaced whole).
void merge_into(nlohmann::json& base, const nlohmann::json& overrides) {
  for (const auto& [key, value] : overrides.items()) {
    if (value.is_object() && base.contains(key) && base[key].is_object())
      merge_into(base[key], value);
    else
      base[key] = value;
  }
}

}  // namespace

Config Config::load_file(const std::filesystem::path& path) {
  Config config = from_yaml(read_file(path), path.string());
  // `base: other.yaml` (relative to this file) makes this file a set of overrides of another,
  // so variants such as configs/test.yaml stay in step with configs/default.yaml.
  if (config.root_.contains("base")) {
    const nlohmann::json base_name = config.root_["base"];
    TBV_CHECK(base_name.is_string(), path.string(), "'base' must name another config file");
    const std::filesystem::path base_path = path.parent_path() / base_name.get<std::string>();
    TBV_CHECK(std::filesystem::weakly_canonical(base_path) != std::filesystem::weakly_canonical(path),
              path.string(), "'base' names the file itself");
    Config merged = load_file(base_path);
    config.root_.erase("base");
    merge_into(merged.root_, config.root_);
    merged.origin_ = path.string();
    return merged;
  }
  return config;
}

Config Config::from_yaml(std::string_view yaml_text, std::string origin) {
  Config config;
  config.origin_ = std::move(origin);
  try {
    const YAML::Node root = YAML::Load(std::string(yaml_text));
    config.root_ = yaml_to_json(root, config.origin_);
  } catch (const YAML::Exception& e) {
    fail(config.origin_, "malformed YAML: {}", e.what());
  }
  if (config.root_.is_null()) config.root_ = nlohmann::json::object();
  if (!config.root_.is_object()) fail(config.origin_, "the top level must be a mapping of sections");
  // The canonical form is JSON text (hashes, records): text that is not UTF-8 cannot have one.
  try {
    (void)config.root_.dump();
  } catch (const nlohmann::json::exception& e) {
    fail(config.origin_, "not valid UTF-8 text ({})", e.what());
  }
  return config;
}

const nlohmann::json& Config::option_value(std::string_view dotted_key) const {
  const OptionSpec& spec = option_spec(dotted_key);
  const nlohmann::json& value = has(dotted_key) ? at(dotted_key) : spec.default_value;
  const std::string problem = spec.problem_with(value);
  if (!problem.empty()) fail(origin_, "key '{}' {}", dotted_key, problem);
  return value;
}

double Config::positive_or(std::string_view dotted_key, double fallback) const {
  const double value = get_or<double>(dotted_key, fallback);
  TBV_CHECK(std::isfinite(value) && value > 0.0, origin_, "key '{}' must be > 0 (got {})", dotted_key, value);
  return value;
}

bool Config::has(std::string_view dotted_key) const {
  const nlohmann::json* node = &root_;
  for (const auto& part : split_key(dotted_key)) {
    if (!node->is_object() || !node->contains(part)) return false;
    node = &(*node)[part];
  }
  return true;
}

const nlohmann::json& Config::at(std::string_view dotted_key) const {
  const nlohmann::json* node = &root_;
  for (const auto& part : split_key(dotted_key)) {
    if (!node->is_object() || !node->contains(part)) fail(origin_, "key '{}' is missing", dotted_key);
    node = &(*node)[part];
  }
  return *node;
}

void Config::set(std::string_view dotted_key, nlohmann::json value) {
  nlohmann::json* node = &root_;
  for (const auto& part : split_key(dotted_key)) {
    if (!node->is_object()) *node = nlohmann::json::object();
    node = &(*node)[part];
  }
  *node = std::move(value);
}

std::string Config::hash_of(const std::vector<std::string>& sections) const {
  nlohmann::json subset = nlohmann::json::object();
  for (const auto& section : sections) subset[section] = root_.contains(section) ? root_[section] : nullptr;
  // nlohmann::json objects are std::map-ordered, so dump() is canonical.
  return sha256_hex(subset.dump());
}

std::string Config::hash() const {
  return sha256_hex(root_.dump());
}

}  // namespace tbv
