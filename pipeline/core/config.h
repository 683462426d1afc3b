#pragma once
// The one config loader. A YAML file (configs/default.yaml documents every key) is read once,
// turned into JSON (so it has one canonical, hashable form) and queried with dotted keys:
//   cfg.get<double>("ingest.frame_spacing_m")
// A missing key or a value of the wrong type is a tbv::Error naming the file and the key.
// Each stage hashes only the sections it reads, so a changed value re-runs just those stages.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace tbv {

class Config {
 public:
  Config() = default;
  static Config load_file(const std::filesystem::path& path);
  static Config from_yaml(std::string_view yaml_text, std::string origin);

  /// The value at a dotted key. T: bool, int, int64_t, double, std::string, std::vector<...>.
  template <typename T>
  T get(std::string_view dotted_key) const {
    const nlohmann::json& node = at(dotted_key);
    try {
      return node.get<T>();
    } catch (const nlohmann::json::exception&) {
      fail(origin_, "key '{}' has the wrong type (value {})", dotted_key, node.dump());
    }
  }
  template <typename T>
  T get_or(std::string_view dotted_key, T fallback) const {
    return has(dotted_key) ? get<T>(dotted_key) : fallback;
  }
  /// A declared option (core/options.h): the value set here, else its declared default. A value
  /// of the wrong type or outside the declared check is a tbv::Error naming the config and key.
  template <typename T>
  T option(std::string_view dotted_key) const {
    return option_value(dotted_key).get<T>();
  }
  const nlohmann::json& option_value(std::string_view dotted_key) const;
  /// A finite number > 0 at the key (fallback when absent); tbv::Error naming the key otherwise.
  double positive_or(std::string_view dotted_key, double fallback) const;
  bool has(std::string_view dotted_key) const;
  const nlohmann::json& at(std::string_view dotted_key) const;

  /// Sets a value (tests and --set overrides); creates intermediate objects.
  void set(std::string_view dotted_key, nlohmann::json value);

  /// SHA-256 of the canonical JSON of the named top-level sections (absent ones count as null).
  std::string hash_of(const std::vector<std::string>& sections) const;
  /// SHA-256 of the whole config.
  std::string hash() const;

  const nlohmann::json& json() const { return root_; }
  const std::string& origin() const { return origin_; }

 private:
  nlohmann::json root_ = nlohmann::json::object();
  std::string origin_;
};

}  // namespace tbv
