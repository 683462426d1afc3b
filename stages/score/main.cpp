// tbv-score: mAcc of change predictions against real-frame labels (docs/stages/labels.md).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "core/error.h"
#include "core/files.h"
#include "core/tool_cli.h"
#include "labels/scoring.h"

namespace {

constexpr const char* kDescription =
    R"(tbv-score: mAcc of map-change predictions on labelled real frames (docs/method.md §9.5).

LABELS.json  a JSON list, one object per frame, as the labels library writes it
             (tbv::write_frame_labels). Read keys:
               log_id (string), timestamp_ns (integer or digit string),
               is_match_reference (bool), is_match_paper (bool),
               class_index_reference, class_index_paper (0..6, optional: per-class counts).
             Other keys (events, distances, categories) are ignored.
PRED.json    a JSON list, one object per frame:
               {"log_id": ..., "timestamp_ns": ..., "is_match": true|false}
             or {"log_id": ..., "timestamp_ns": ..., "score": P(map matches)} with --threshold T
             (is_match = score >= T). is_match wins when both are given.
Frames are matched by (log_id, timestamp_ns). Changed = is_match false.
mAcc = mean of the accuracy on changed frames and on unchanged frames; a class without
frames has no accuracy (printed as nan, JSON null) and then mAcc is nan too.
Exit status: 0 on success, 1 on input errors (one line naming the file), 2 on usage errors,
3 when --json cannot be written.)";

std::string fraction(double x) {
  return std::isnan(x) ? std::string("nan") : fmt::format("{:.4f}", x);
}

void print_report(const tbv::ScoreReport& report) {
  const tbv::MaccResult& m = report.macc;
  fmt::print("rule: {}\n", tbv::label_rule_name(report.rule));
  fmt::print("mAcc: {}\n", fraction(m.macc()));
  fmt::print("accuracy changed:   {} ({}/{})\n", fraction(m.accuracy_changed()),
             m.correct(tbv::kChangedClass), m.frames(tbv::kChangedClass));
  fmt::print("accuracy unchanged: {} ({}/{})\n", fraction(m.accuracy_unchanged()),
             m.correct(tbv::kUnchangedClass), m.frames(tbv::kUnchangedClass));
  fmt::print("confusion [true][predicted] (changed, unchanged): [[{}, {}], [{}, {}]]\n", m.confusion[0][0],
             m.confusion[0][1], m.confusion[1][0], m.confusion[1][1]);
  for (int c = 0; c < tbv::kMapChangeClassCount; ++c) {
    const auto n = report.frames_per_class[static_cast<std::size_t>(c)];
    if (n == 0) continue;
    const auto k = report.correct_per_class[static_cast<std::size_t>(c)];
    fmt::print("  class {} {}: {}/{} correct\n", c,
               tbv::map_change_class_name(static_cast<tbv::MapChangeClass>(c)), k, n);
  }
  if (std::isnan(m.macc()))
    fmt::print("note: a class has no frames, so its accuracy and mAcc are undefined (nan)\n");
  for (const auto& key : report.missing_predictions)
    fmt::print("missing prediction: {} {}\n", key.log_id, key.timestamp_ns);
  if (report.unused_predictions > 0)
    fmt::print("predictions for unlabelled frames (ignored): {}\n", report.unused_predictions);
}

}  // namespace

int main(int argc, char** argv) {
  tbv::ToolCli cli({"tbv-score", kDescription, {}, false});
  std::string labels_path, predictions_path, json_path, rule_name = "reference";
  std::optional<double> threshold;
  bool allow_missing = false;
  CLI::App& app = cli.app();
  app.add_option("--labels", labels_path, "LABELS.json (see above)")->required();
  app.add_option("--predictions", predictions_path, "PRED.json (see above)")->required();
  app.add_option("--rule", rule_name,
                 "which label to score against: reference (Euclidean < 20 m, Ref code) or "
                 "paper (l-inf < 20 m)")
      ->check(CLI::IsMember({"reference", "paper"}));
  app.add_option("--threshold", threshold, "turn 'score' (P(match)) into is_match = score >= threshold");
  app.add_flag("--allow-missing", allow_missing,
               "score only the frames that have a prediction instead of failing");
  app.add_option("--json", json_path, "also write the report as JSON to this file");
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    const tbv::LabelRule rule = rule_name == "paper" ? tbv::LabelRule::paper : tbv::LabelRule::reference;
    const auto labels = tbv::load_scoring_labels(labels_path);
    const auto predictions = tbv::load_predictions(predictions_path, threshold);
    const tbv::ScoreReport report = tbv::score_predictions(labels, predictions, rule);
    print_report(report);
    if (!json_path.empty())
      tbv::write_file_atomic(json_path, tbv::score_report_to_json(report).dump(2) + "\n");
    if (!report.missing_predictions.empty() && !allow_missing) {
      cli.error(fmt::format("{}: {} labelled frame(s) have no prediction (use --allow-missing)",
                            predictions_path, report.missing_predictions.size()));
      return tbv::kExitInputFailed;
    }
    return tbv::kExitOk;
  });
}
