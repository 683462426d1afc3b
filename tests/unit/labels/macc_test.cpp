// mAcc on known confusions, the scoring library and tbv-score end to end (docs/method.md §9.5).
#include "labels/macc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"
#include "core/files.h"
#include "labels/scoring.h"
#include "test_support.h"

namespace tbv {
namespace {

TEST(Macc, ThreeOfFourChangedAndOneOfTwoUnchanged) {
  // (true is_match, predicted is_match); changed = is_match false.
  const std::vector<std::pair<bool, bool>> pairs = {{false, false}, {false, false}, {false, false},
                                                    {false, true},  {true, true},   {true, false}};
  const MaccResult r = compute_macc(pairs);
  EXPECT_EQ(r.frames(kChangedClass), 4);
  EXPECT_EQ(r.frames(kUnchangedClass), 2);
  EXPECT_DOUBLE_EQ(r.accuracy_changed(), 0.75);
  EXPECT_DOUBLE_EQ(r.accuracy_unchanged(), 0.5);
  EXPECT_DOUBLE_EQ(r.macc(), 0.625);
  EXPECT_EQ(r.confusion[0][0], 3);
  EXPECT_EQ(r.confusion[0][1], 1);
  EXPECT_EQ(r.confusion[1][0], 1);
  EXPECT_EQ(r.confusion[1][1], 1);
}

TEST(Macc, AClassWithoutFramesIsNaNNotADivisionByZero) {
  const std::vector<std::pair<bool, bool>> only_unchanged = {{true, true}, {true, false}};
  const MaccResult r = compute_macc(only_unchanged);
  EXPECT_TRUE(std::isnan(r.accuracy_changed()));
  EXPECT_DOUBLE_EQ(r.accuracy_unchanged(), 0.5);
  EXPECT_TRUE(std::isnan(r.macc()));
  EXPECT_TRUE(std::isnan(compute_macc({}).macc()));
}

constexpr const char* kLabels = R"([
  {"log_id": "A", "timestamp_ns": 1, "is_match_reference": false, "is_match_paper": false, "class_index_reference": 1, "class_index_paper": 1},
  {"log_id": "A", "timestamp_ns": 2, "is_match_reference": false, "is_match_paper": false, "class_index_reference": 3, "class_index_paper": 3},
  {"log_id": "A", "timestamp_ns": 3, "is_match_reference": false, "is_match_paper": false, "class_index_reference": 3, "class_index_paper": 3},
  {"log_id": "B", "timestamp_ns": 1, "is_match_reference": false, "is_match_paper": false, "class_index_reference": 2, "class_index_paper": 2},
  {"log_id": "B", "timestamp_ns": 2, "is_match_reference": true, "is_match_paper": false, "class_index_reference": 0, "class_index_paper": 3},
  {"log_id": "B", "timestamp_ns": "3", "is_match_reference": true, "is_match_paper": true}
])";

// Changed frames: A1, A2, A3 right, B1 wrong; unchanged (reference): B2 right, B3 wrong.
constexpr const char* kPredictions = R"([
  {"log_id": "A", "timestamp_ns": 1, "is_match": false},
  {"log_id": "A", "timestamp_ns": 2, "score": 0.2},
  {"log_id": "A", "timestamp_ns": 3, "is_match": false, "score": 0.9},
  {"log_id": "B", "timestamp_ns": 1, "is_match": true},
  {"log_id": "B", "timestamp_ns": 2, "score": 0.7},
  {"log_id": "B", "timestamp_ns": 3, "is_match": false},
  {"log_id": "C", "timestamp_ns": 9, "is_match": true}
])";

TEST(Scoring, MatchesFramesAndCountsPerClass) {
  const auto labels = parse_scoring_labels(kLabels, "labels.json");
  const auto predictions = parse_predictions(kPredictions, "pred.json", 0.5);
  const ScoreReport ref = score_predictions(labels, predictions, LabelRule::reference);
  EXPECT_DOUBLE_EQ(ref.macc.macc(), 0.625);
  EXPECT_EQ(ref.unused_predictions, 1u);
  EXPECT_TRUE(ref.missing_predictions.empty());
  EXPECT_EQ(ref.frames_per_class[3], 2);
  EXPECT_EQ(ref.correct_per_class[3], 2);
  EXPECT_EQ(ref.frames_per_class[2], 1);
  EXPECT_EQ(ref.correct_per_class[2], 0);
  EXPECT_EQ(ref.frames_per_class[0], 1);  // B3 has no class index
  // Paper rule: B2 is changed and predicted unchanged -> changed 3/5, unchanged 0/1.
  const ScoreReport paper = score_predictions(labels, predictions, LabelRule::paper);
  EXPECT_DOUBLE_EQ(paper.macc.accuracy_changed(), 0.6);
  EXPECT_DOUBLE_EQ(paper.macc.accuracy_unchanged(), 0.0);
  const nlohmann::json j = score_report_to_json(ref);
  EXPECT_EQ(j["macc"], 0.625);
  EXPECT_EQ(j["confusion"]["true_changed"]["predicted_unchanged"], 1);
  EXPECT_TRUE(j["per_true_class"]["add_bike_lane"]["accuracy"].is_null());
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Scoring, InputErrorsNameTheFileAndEntry) {
  EXPECT_EQ(error_of([] {
              parse_predictions(R"([{"log_id": "A", "timestamp_ns": 1, "score": 0.3}])", "p.json", {});
            }),
            "p.json: entry 0: has only a 'score'; give --threshold to turn scores into is_match");
  EXPECT_EQ(error_of([] {
              parse_predictions(R"([{"log_id": "A", "timestamp_ns": 1.5, "is_match": true}])", "p.json", {});
            }),
            "p.json: entry 0: 'timestamp_ns' must be an integer (or a string of digits)");
  EXPECT_EQ(error_of([] {
              parse_predictions(R"([{"log_id": "A", "timestamp_ns": 1, "is_match": true},
                                   {"log_id": "A", "timestamp_ns": 1, "is_match": false}])",
                                "p.json", {});
            }),
            "p.json: entry 1: frame (A, 1) repeats entry 0");
  EXPECT_EQ(error_of([] {
              parse_scoring_labels(R"([{"log_id": "A", "timestamp_ns": 1, "is_match_paper": true}])",
                                   "l.json");
            }),
            "l.json: entry 0: 'is_match_reference' is missing");
  EXPECT_EQ(error_of([] { parse_scoring_labels(R"({"a": 1})", "l.json"); }),
            "l.json: the labels must be a JSON list of per-frame objects");
}

class TbvScore : public ::testing::Test {
 protected:
  void SetUp() override {
    binary_ = (testing::binary_dir() / "bin" / "tbv-score").string();
    ASSERT_TRUE(std::filesystem::exists(binary_)) << "build the tbv-score target first: " << binary_;
    write_file_atomic(dir_ / "labels.json", kLabels);
    write_file_atomic(dir_ / "pred.json", kPredictions);
  }
  testing::CommandResult run(const std::string& args) {
    return testing::run_command(testing::shell_quote(binary_) + " " + args);
  }
  std::string path(const std::string& name) const { return testing::shell_quote(dir_ / name); }

  testing::ScratchDir dir_;
  std::string binary_;
};

TEST_F(TbvScore, PrintsMaccAndWritesJson) {
  const auto r = run("--labels " + path("labels.json") + " --predictions " + path("pred.json") +
                     " --threshold 0.5 --json " + path("report.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("mAcc: 0.6250"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("accuracy changed:   0.7500 (3/4)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("accuracy unchanged: 0.5000 (1/2)"), std::string::npos) << r.output;
  const auto report = nlohmann::json::parse(read_file(dir_ / "report.json"));
  EXPECT_EQ(report["macc"], 0.625);
  EXPECT_EQ(report["rule"], "reference");
  const auto paper = run("--labels " + path("labels.json") + " --predictions " + path("pred.json") +
                         " --threshold 0.5 --rule paper");
  ASSERT_EQ(paper.exit_code, 0) << paper.output;
  EXPECT_NE(paper.output.find("mAcc: 0.3000"), std::string::npos) << paper.output;
}

TEST_F(TbvScore, MissingPredictionsFailUnlessAllowed) {
  write_file_atomic(dir_ / "few.json", R"([{"log_id": "A", "timestamp_ns": 1, "is_match": false},
                                           {"log_id": "B", "timestamp_ns": 3, "is_match": true}])");
  const auto strict = run("--labels " + path("labels.json") + " --predictions " + path("few.json"));
  EXPECT_EQ(strict.exit_code, 1) << strict.output;
  EXPECT_NE(strict.output.find("missing prediction: A 2"), std::string::npos) << strict.output;
  EXPECT_NE(strict.output.find("few.json: 4 labelled frame(s) have no prediction (use --allow-missing)"),
            std::string::npos)
      << strict.output;
  const auto lenient =
      run("--labels " + path("labels.json") + " --predictions " + path("few.json") + " --allow-missing");
  EXPECT_EQ(lenient.exit_code, 0) << lenient.output;
  EXPECT_NE(lenient.output.find("mAcc: 1.0000"), std::string::npos) << lenient.output;
}

TEST_F(TbvScore, BadInputsGiveOneLineNamingTheFile) {
  write_file_atomic(dir_ / "broken.json", "[{");
  const auto broken = run("--labels " + path("labels.json") + " --predictions " + path("broken.json"));
  EXPECT_EQ(broken.exit_code, 1);
  EXPECT_EQ(broken.output.rfind("tbv-score: error: " + (dir_ / "broken.json").string() + ": not valid JSON", 0), 0u)
      << broken.output;
  EXPECT_EQ(std::count(broken.output.begin(), broken.output.end(), '\n'), 1) << broken.output;
  const auto absent = run("--labels " + path("nope.json") + " --predictions " + path("pred.json"));
  EXPECT_EQ(absent.exit_code, 1);
  EXPECT_NE(absent.output.find("nope.json"), std::string::npos) << absent.output;
  const auto usage = run("--labels " + path("labels.json"));
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
  const auto help = run("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("PRED.json"), std::string::npos);
}

}  // namespace
}  // namespace tbv
