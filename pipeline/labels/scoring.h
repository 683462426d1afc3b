#pragma once
// Scoring predictions against frame labels (the library side of tbv-score).
//
// LABELS.json: the array frame_labels_to_json() writes; for scoring only log_id, timestamp_ns,
// is_match_reference, is_match_paper, class_index_reference and class_index_paper are read
// (other keys are ignored, so hand-written label files may omit them).
// PRED.json: an array of {log_id, timestamp_ns, is_match: bool} or {log_id, timestamp_ns,
// score: number} where score is the predicted probability that the map MATCHES the world
// (is_match = score >= threshold). When both are present is_match wins.
// Frames are keyed by (log_id, timestamp_ns); duplicates in either file are errors.
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "labels/frame_labels.h"
#include "labels/macc.h"
#include "map/change_type.h"

namespace tbv {

struct ScoringLabel {
  std::string log_id;
  std::int64_t timestamp_ns = 0;
  bool is_match_reference = true;
  bool is_match_paper = true;
  int class_index_reference = 0;
  int class_index_paper = 0;

  bool is_match(LabelRule rule) const {
    return rule == LabelRule::reference ? is_match_reference : is_match_paper;
  }
  int class_index(LabelRule rule) const {
    return rule == LabelRule::reference ? class_index_reference : class_index_paper;
  }
};

struct Prediction {
  std::string log_id;
  std::int64_t timestamp_ns = 0;
  bool is_match = true;
};

/// Parse the files (or their text; `where` names the source). Errors: tbv::Error(where,
/// "entry 3: ..."). `threshold` is needed for entries that carry only a score.
std::vector<ScoringLabel> parse_scoring_labels(std::string_view json_text, const std::string& where);
std::vector<ScoringLabel> load_scoring_labels(const std::filesystem::path& path);
std::vector<Prediction> parse_predictions(std::string_view json_text, const std::string& where,
                                          std::optional<double> threshold);
std::vector<Prediction> load_predictions(const std::filesystem::path& path, std::optional<double> threshold);

struct FrameKey {
  std::string log_id;
  std::int64_t timestamp_ns = 0;
  auto operator<=>(const FrameKey&) const = default;
};

struct ScoreReport {
  LabelRule rule = LabelRule::reference;
  MaccResult macc;
  /// Frames per true map-side class index and how many of them were predicted correctly.
  std::array<std::int64_t, kChangeTypeCount> frames_per_class{};
  std::array<std::int64_t, kChangeTypeCount> correct_per_class{};
  std::vector<FrameKey> missing_predictions;  // labelled frames without a prediction (label order)
  std::size_t unused_predictions = 0;         // predictions for frames not in the labels
};

/// Matches predictions to labels; labelled frames without a prediction are listed and skipped.
ScoreReport score_predictions(const std::vector<ScoringLabel>& labels,
                              const std::vector<Prediction>& predictions, LabelRule rule);

/// The report as JSON (NaN accuracies as null).
nlohmann::json score_report_to_json(const ScoreReport& report);

}  // namespace tbv
