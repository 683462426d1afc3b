#include "labels/scoring.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <map>

#include "core/error.h"
#include "core/files.h"

namespace tbv {

namespace {

using nlohmann::json;

json parse_list(std::string_view text, const std::string& where, const char* what) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    fail(where, "not valid JSON: {}", e.what());
  }
  if (!root.is_array()) fail(where, "{} must be a JSON list of per-frame objects", what);
  return root;
}

const json& field(const json& entry, const char* key, const std::string& where, std::size_t index) {
  const auto it = entry.find(key);
  if (it == entry.end()) fail(where, "entry {}: '{}' is missing", index, key);
  return *it;
}

// An integer, or a string of decimal digits (JSON readers that use doubles lose precision on
// 19-digit nanosecond timestamps, so writers may quote them).
std::int64_t read_timestamp(const json& value, const std::string& where, std::size_t index) {
  if (value.is_number_integer()) {
    if (value.is_number_unsigned() &&
        value.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      fail(where, "entry {}: 'timestamp_ns' is out of range", index);
    return value.get<std::int64_t>();
  }
  if (value.is_string()) {
    const std::string& text = value.get_ref<const std::string&>();
    std::int64_t ts = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), ts);
    if (ec == std::errc() && end == text.data() + text.size() && !text.empty()) return ts;
  }
  fail(where, "entry {}: 'timestamp_ns' must be an integer (or a string of digits)", index);
}

std::string read_log_id(const json& entry, const std::string& where, std::size_t index) {
  const json& value = field(entry, "log_id", where, index);
  if (!value.is_string() || value.get_ref<const std::string&>().empty())
    fail(where, "entry {}: 'log_id' must be a non-empty string", index);
  return value.get<std::string>();
}

bool read_bool(const json& entry, const char* key, const std::string& where, std::size_t index) {
  const json& value = field(entry, key, where, index);
  if (!value.is_boolean()) fail(where, "entry {}: '{}' must be true or false", index, key);
  return value.get<bool>();
}

int read_class_index(const json& entry, const char* key, const std::string& where, std::size_t index) {
  const auto it = entry.find(key);
  if (it == entry.end()) return -1;  // optional for scoring; per-class counts skip it
  if (!it->is_number_integer() || it->get<std::int64_t>() < 0 ||
      it->get<std::int64_t>() >= kMapChangeClassCount)
    fail(where, "entry {}: '{}' must be an integer 0..6", index, key);
  return static_cast<int>(it->get<std::int64_t>());
}

bool predicted_is_match(const json& entry, const std::string& where, std::size_t index,
                        std::optional<double> threshold) {
  if (entry.contains("is_match")) return read_bool(entry, "is_match", where, index);
  const auto score = entry.find("score");
  if (score == entry.end()) fail(where, "entry {}: needs 'is_match' (bool) or 'score' (number)", index);
  if (!score->is_number() || !std::isfinite(score->get<double>()))
    fail(where, "entry {}: 'score' must be a finite number", index);
  if (!threshold)
    fail(where, "entry {}: has only a 'score'; give --threshold to turn scores into is_match", index);
  return score->get<double>() >= *threshold;
}

template <typename T>
void check_unique(const std::vector<T>& items, const std::string& where) {
  std::map<FrameKey, std::size_t> seen;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto [it, inserted] = seen.emplace(FrameKey{items[i].log_id, items[i].timestamp_ns}, i);
    if (!inserted)
      fail(where, "entry {}: frame ({}, {}) repeats entry {}", i, items[i].log_id, items[i].timestamp_ns,
           it->second);
  }
}

json number_or_null(double x) {
  return std::isnan(x) ? json(nullptr) : json(x);
}

}  // namespace

std::vector<ScoringLabel> parse_scoring_labels(std::string_view json_text, const std::string& where) {
  const json root = parse_list(json_text, where, "the labels");
  std::vector<ScoringLabel> labels;
  for (std::size_t i = 0; i < root.size(); ++i) {
    const json& entry = root[i];
    if (!entry.is_object()) fail(where, "entry {}: must be an object", i);
    ScoringLabel label;
    label.log_id = read_log_id(entry, where, i);
    label.timestamp_ns = read_timestamp(field(entry, "timestamp_ns", where, i), where, i);
    label.is_match_reference = read_bool(entry, "is_match_reference", where, i);
    label.is_match_paper = read_bool(entry, "is_match_paper", where, i);
    label.class_index_reference = read_class_index(entry, "class_index_reference", where, i);
    label.class_index_paper = read_class_index(entry, "class_index_paper", where, i);
    labels.push_back(std::move(label));
  }
  check_unique(labels, where);
  return labels;
}

std::vector<ScoringLabel> load_scoring_labels(const std::filesystem::path& path) {
  return parse_scoring_labels(read_file(path), path.string());
}

std::vector<Prediction> parse_predictions(std::string_view json_text, const std::string& where,
                                          std::optional<double> threshold) {
  const json root = parse_list(json_text, where, "the predictions");
  std::vector<Prediction> predictions;
  for (std::size_t i = 0; i < root.size(); ++i) {
    const json& entry = root[i];
    if (!entry.is_object()) fail(where, "entry {}: must be an object", i);
    Prediction p;
    p.log_id = read_log_id(entry, where, i);
    p.timestamp_ns = read_timestamp(field(entry, "timestamp_ns", where, i), where, i);
    p.is_match = predicted_is_match(entry, where, i, threshold);
    predictions.push_back(std::move(p));
  }
  check_unique(predictions, where);
  return predictions;
}

std::vector<Prediction> load_predictions(const std::filesystem::path& path, std::optional<double> threshold) {
  return parse_predictions(read_file(path), path.string(), threshold);
}

ScoreReport score_predictions(const std::vector<ScoringLabel>& labels,
                              const std::vector<Prediction>& predictions, LabelRule rule) {
  std::map<FrameKey, bool> predicted;
  for (const Prediction& p : predictions) predicted.emplace(FrameKey{p.log_id, p.timestamp_ns}, p.is_match);
  ScoreReport report;
  report.rule = rule;
  std::size_t used = 0;
  for (const ScoringLabel& label : labels) {
    const FrameKey key{label.log_id, label.timestamp_ns};
    const auto it = predicted.find(key);
    if (it == predicted.end()) {
      report.missing_predictions.push_back(key);
      continue;
    }
    ++used;
    const bool truth = label.is_match(rule);
    accumulate(report.macc, truth, it->second);
    const int cls = label.class_index(rule);
    if (cls >= 0) {
      ++report.frames_per_class[static_cast<std::size_t>(cls)];
      if (truth == it->second) ++report.correct_per_class[static_cast<std::size_t>(cls)];
    }
  }
  report.unused_predictions = predictions.size() - used;
  return report;
}

json score_report_to_json(const ScoreReport& report) {
  const MaccResult& m = report.macc;
  json per_class = json::object();
  for (int c = 0; c < kMapChangeClassCount; ++c) {
    const auto n = report.frames_per_class[static_cast<std::size_t>(c)];
    const auto k = report.correct_per_class[static_cast<std::size_t>(c)];
    per_class[std::string(map_change_class_name(static_cast<MapChangeClass>(c)))] = {
        {"frames", n},
        {"correct", k},
        {"accuracy", n == 0 ? json(nullptr) : json(static_cast<double>(k) / static_cast<double>(n))}};
  }
  json missing = json::array();
  for (const FrameKey& key : report.missing_predictions)
    missing.push_back({{"log_id", key.log_id}, {"timestamp_ns", key.timestamp_ns}});
  return {
      {"rule", label_rule_name(report.rule)},
      {"macc", number_or_null(m.macc())},
      {"accuracy_changed", number_or_null(m.accuracy_changed())},
      {"accuracy_unchanged", number_or_null(m.accuracy_unchanged())},
      {"frames_changed", m.frames(kChangedClass)},
      {"frames_unchanged", m.frames(kUnchangedClass)},
      {"correct_changed", m.correct(kChangedClass)},
      {"correct_unchanged", m.correct(kUnchangedClass)},
      {"confusion",
       {{"true_changed",
         {{"predicted_changed", m.confusion[0][0]}, {"predicted_unchanged", m.confusion[0][1]}}},
        {"true_unchanged",
         {{"predicted_changed", m.confusion[1][0]}, {"predicted_unchanged", m.confusion[1][1]}}}}},
      {"per_true_class", per_class},
      {"missing_predictions", missing},
      {"unused_predictions", report.unused_predictions},
  };
}

}  // namespace tbv
