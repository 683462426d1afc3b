#pragma once
// Declared config options, in the manner of PDAL's stage options: every key a stage reads is
// declared once (core/option_table.cpp) with its type, default, check and a one-line help. That
// declaration is what the readers (`Config::option<T>`), the validation of a whole config
// (unknown keys, wrong types, values out of range), `--print-options` and the test that
// configs/default.yaml documents exactly these keys with these defaults all use.
#include <nlohmann/json.hpp>

#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace tbv {

class Config;

enum class OptionType { Flag, Integer, Number, Text, TextList };
std::string_view to_string(OptionType type);

struct OptionSpec {
  std::string key;  // dotted: "perturb.fringe_m"
  OptionType type = OptionType::Text;
  nlohmann::json default_value;
  std::string help;
  // Numbers (Integer, Number): the allowed interval.
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  // Text: the allowed words (empty = any text). Number: words accepted besides a number.
  std::vector<std::string> words;

  /// "a number > 0", "one of crop, none or a number > 0", ... (error messages, --print-options).
  std::string expectation() const;
  /// Empty when `value` is acceptable, else what is wrong ("must be in 1..100, got 0").
  std::string problem_with(const nlohmann::json& value) const;
};

/// Every declared option, section by section in the order of configs/default.yaml.
const std::vector<OptionSpec>& declared_options();
/// The declaration of `key`, or nullptr.
const OptionSpec* find_option(std::string_view key);
/// The declaration of `key`; a key read by the code must be declared (std::logic_error if not).
const OptionSpec& option_spec(std::string_view key);
/// The declared key nearest to `key` (edit distance), to suggest for a typo.
std::string closest_option(std::string_view key);

/// The declared default, typed: struct members take their defaults from here, so the value is
/// written once.
template <typename T>
T option_default(std::string_view key) {
  return option_spec(key).default_value.get<T>();
}

/// Checks a whole config: every key declared, every value of its type and within its check.
/// Throws tbv::Error naming the config's origin and the first bad key (for an unknown key, with
/// the closest declared one).
void validate_config(const Config& config);
/// Checks one `--set key=value` assignment the same way (where = "--set").
void validate_assignment(std::string_view key, const nlohmann::json& value);

/// The declarations of the given top-level sections as a table for --print-options.
std::string describe_options(const std::vector<std::string>& sections);

}  // namespace tbv
