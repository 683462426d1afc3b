#include "core/options.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/config.h"
#include "core/error.h"

namespace tbv {
namespace {

std::string join_words(const std::vector<std::string>& words, std::string_view last_sep) {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) out += i + 1 == words.size() ? std::string(last_sep) : std::string(", ");
    out += words[i];
  }
  return out;
}

std::string format_bound(double v) {
  if (std::abs(v) >= 1e15) return fmt::format("{:g}", v);
  return v == std::floor(v) ? fmt::format("{}", static_cast<long long>(v)) : fmt::format("{}", v);
}

std::string interval(const OptionSpec& spec) {
  const bool has_min = std::isfinite(spec.min), has_max = std::isfinite(spec.max);
  if (spec.type == OptionType::Integer && has_min && has_max)
    return fmt::format("in {}..{}", format_bound(spec.min), format_bound(spec.max));
  if (has_min && has_max) return fmt::format("in [{}, {}]", format_bound(spec.min), format_bound(spec.max));
  if (has_min) return fmt::format("{} {}", spec.min_exclusive ? ">" : ">=", format_bound(spec.min));
  if (has_max) return fmt::format("<= {}", format_bound(spec.max));
  return "";
}

bool in_interval(const OptionSpec& spec, double v) {
  if (!std::isfinite(v)) return false;
  if (spec.min_exclusive ? v <= spec.min : v < spec.min) return false;
  return v <= spec.max;
}

/// Levenshtein distance of `a` and `b`, or `bound` if it is at least `bound`: a row whose smallest
/// entry reaches the bound can only grow, so the rest is not computed.
std::size_t edit_distance(std::string_view a, std::string_view b, std::size_t bound) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    std::size_t row_min = row[0];
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
      row_min = std::min(row_min, row[j]);
    }
    if (row_min >= bound) return bound;
  }
  return std::min(row[b.size()], bound);
}

/// Whether some declared key lies below `prefix` (so `prefix` is a section, not a typo).
bool is_section(std::string_view prefix) {
  const std::string head = std::string(prefix) + ".";
  return std::any_of(declared_options().begin(), declared_options().end(),
                     [&](const OptionSpec& spec) { return spec.key.rfind(head, 0) == 0; });
}

void check_value(std::string_view key, const nlohmann::json& value, const std::string& where) {
  const OptionSpec* spec = find_option(key);
  if (spec == nullptr)
    fail(where, "unknown key '{}' (the closest declared key is '{}')", key, closest_option(key));
  const std::string problem = spec->problem_with(value);
  if (!problem.empty()) fail(where, "key '{}' {}", key, problem);
}

/// Walks the config's leaves; a mapping is descended into unless it is a declared key itself (so a
/// misspelt section reports each key below it, with the closest declared key).
void check_node(const nlohmann::json& node, const std::string& prefix, const std::string& where) {
  for (const auto& [name, value] : node.items()) {
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    if (find_option(key) != nullptr) {
      check_value(key, value, where);
    } else if (value.is_object() && !value.empty()) {
      check_node(value, key, where);
    } else if (is_section(key)) {
      if (!value.is_null() && !value.is_object())
        fail(where, "'{}' is a section and must be a mapping of keys", key);
    } else {
      check_value(key, value, where);  // unknown: names the closest declared key
    }
  }
}

}  // namespace

std::string_view to_string(OptionType type) {
  switch (type) {
    case OptionType::Flag: return "flag";
    case OptionType::Integer: return "integer";
    case OptionType::Number: return "number";
    case OptionType::Text: return "text";
    case OptionType::TextList: return "text list";
  }
  return "text";
}

std::string OptionSpec::expectation() const {
  switch (type) {
    case OptionType::Flag: return "true or false";
    case OptionType::TextList: return "a list of texts";
    case OptionType::Text: return words.empty() ? "a text" : join_words(words, " or ");
    case OptionType::Integer:
    case OptionType::Number: {
      const std::string kind = type == OptionType::Integer ? "an integer" : "a number";
      const std::string range = interval(*this);
      const std::string numeric = range.empty() ? kind : kind + " " + range;
      return words.empty() ? numeric : join_words(words, ", ") + " or " + numeric;
    }
  }
  return "";
}

std::string OptionSpec::problem_with(const nlohmann::json& value) const {
  const std::string wrong = fmt::format("must be {}, got {}", expectation(), value.dump());
  switch (type) {
    case OptionType::Flag: return value.is_boolean() ? "" : wrong;
    case OptionType::TextList: {
      if (!value.is_array()) return wrong;
      for (const auto& item : value)
        if (!item.is_string()) return wrong;
      return "";
    }
    case OptionType::Text:
      if (!value.is_string()) return wrong;
      if (!words.empty() && std::find(words.begin(), words.end(), value.get<std::string>()) == words.end())
        return wrong;
      return "";
    case OptionType::Integer:
      if (!value.is_number_integer() || !in_interval(*this, value.get<double>())) return wrong;
      return "";
    case OptionType::Number:
      if (value.is_string() && std::find(words.begin(), words.end(), value.get<std::string>()) != words.end())
        return "";
      if (!value.is_number() || !in_interval(*this, value.get<double>())) return wrong;
      return "";
  }
  return wrong;
}

const OptionSpec* find_option(std::string_view key) {
  for (const OptionSpec& spec : declared_options())
    if (spec.key == key) return &spec;
  return nullptr;
}

const OptionSpec& option_spec(std::string_view key) {
  const OptionSpec* spec = find_option(key);
  if (spec == nullptr) throw std::logic_error(fmt::format("config key '{}' is read but not declared", key));
  return *spec;
}

std::string closest_option(std::string_view key) {
  // Only a key's first characters matter for a suggestion; a bound keeps an absurdly long key
  // (a pasted file, a fuzzer's input) from costing its length times every declared key.
  constexpr std::size_t kComparedLength = 80;
  key = key.substr(0, kComparedLength);
  const OptionSpec* best = nullptr;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const OptionSpec& spec : declared_options()) {
    const std::size_t length_gap =
        key.size() > spec.key.size() ? key.size() - spec.key.size() : spec.key.size() - key.size();
    if (length_gap >= best_distance) continue;  // the distance is at least the length gap
    const std::size_t d = edit_distance(key, spec.key, best_distance);
    if (d < best_distance) best = &spec, best_distance = d;
  }
  return best == nullptr ? "" : best->key;
}

void validate_config(const Config& config) {
  check_node(config.json(), "", config.origin());
}

void validate_assignment(std::string_view key, const nlohmann::json& value) {
  check_value(key, value, "--set");
}

std::string describe_options(const std::vector<std::string>& sections) {
  std::string out;
  for (const OptionSpec& spec : declared_options()) {
    const std::string section = spec.key.substr(0, spec.key.find('.'));
    if (std::find(sections.begin(), sections.end(), section) == sections.end()) continue;
    out += fmt::format("{}\n    {}; default {}; {}\n", spec.key, spec.expectation(),
                       spec.default_value.dump(), spec.help);
  }
  return out;
}

}  // namespace tbv
