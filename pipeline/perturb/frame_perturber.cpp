#include "perturb/frame_perturber.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace tbv {

using nlohmann::json;

std::vector<Perturbation> perturb_frame(const LocalMap& base, const PerturbOptions& options,
                                        const std::string& log_id, std::int64_t timestamp_ns,
                                        const std::string& perturb_config_hash) {
  std::vector<Perturbation> out;
  out.reserve(kSyntheticChanges.size());
  for (const ChangeType type : kSyntheticChanges)
    out.push_back(
        apply_change(type, base, options,
                     perturbation_seed(log_id, timestamp_ns, class_index(type), perturb_config_hash)));
  return out;
}

cv::Range dirty_rows(const Perturbation& p, const BevCanvas& canvas, double margin_m) {
  const int n = canvas.size_px();
  if (p.change_box.isEmpty()) return {0, n};
  // City +y is image up: the box's top edge (max y) gives the first row.
  const double top = canvas.city_to_pixel({p.change_box.min().x(), p.change_box.max().y() + margin_m}).y();
  const double bottom = canvas.city_to_pixel({p.change_box.min().x(), p.change_box.min().y() - margin_m}).y();
  const double first = std::floor(top - 0.5), last = std::ceil(bottom + 0.5);
  if (!(first < n) || !(last >= 0)) return {0, 0};  // entirely off the canvas: nothing to redraw
  return {static_cast<int>(std::max(0.0, first)), static_cast<int>(std::min<double>(n, last + 1))};
}

void PerturbYields::add_frame(const std::vector<Perturbation>& frame) {
  ++frames_;
  ++examples_[class_index(ChangeType::NoChange)];
  for (const Perturbation& p : frame) {
    const int i = class_index(p.type);
    if (p.ok)
      ++examples_[i];
    else
      ++reasons_[i][p.reason];
  }
}

void PerturbYields::merge(const PerturbYields& other) {
  frames_ += other.frames_;
  for (std::size_t i = 0; i < examples_.size(); ++i) {
    examples_[i] += other.examples_[i];
    for (const auto& [reason, n] : other.reasons_[i]) reasons_[i][reason] += n;
  }
}

int PerturbYields::examples(ChangeType type) const {
  return examples_[class_index(type)];
}

double PerturbYields::share(ChangeType type) const {
  return frames_ == 0 ? 0.0 : static_cast<double>(examples(type)) / frames_;
}

const std::map<std::string, int>& PerturbYields::impossible_reasons(ChangeType type) const {
  return reasons_[class_index(type)];
}

json PerturbYields::to_json(const std::string& log_id) const {
  json types = json::array();
  for (const ChangeType type : kAllVariants) {
    json reasons = json::object();
    for (const auto& [reason, n] : impossible_reasons(type)) reasons[reason] = n;
    types.push_back({{"change_type", std::string(tbv::to_string(type))},
                     {"class_index", class_index(type)},
                     {"examples", examples(type)},
                     {"share_of_frames", share(type)},
                     {"impossible", reasons}});
  }
  return {{"format", "tbvgen.perturb_yields/1"},
          {"log_id", log_id},
          {"frames", frames_},
          {"change_types", types}};
}

json PerturbYields::summary_json() const {
  json out = {{"frames", frames_}};
  int negatives = 0;
  for (const ChangeType type : kSyntheticChanges) {
    out[std::string(tbv::to_string(type))] = examples(type);
    negatives += examples(type);
  }
  out["negatives"] = negatives;
  return out;
}

std::string PerturbYields::table() const {
  std::string out = fmt::format("{:<34} {:>8} {:>8}\n", "change", "examples", "share");
  for (const ChangeType type : kAllVariants)
    out += fmt::format("{:<34} {:>8} {:>7.1f}%\n", tbv::to_string(type), examples(type), 100.0 * share(type));
  return out;
}

namespace {

const cv::Scalar kMagenta(255, 0, 255);  // RGB images

cv::Mat tile_of(const cv::Mat& raster, int tile_px) {
  cv::Mat tile;
  cv::resize(raster, tile, cv::Size(tile_px, tile_px), 0, 0, cv::INTER_AREA);
  return tile;
}

void outline_box(cv::Mat& tile, const Eigen::AlignedBox2d& box, const BevCanvas& canvas) {
  if (box.isEmpty()) return;
  const double scale = static_cast<double>(tile.cols) / canvas.size_px();
  const Eigen::Vector2d a = canvas.city_to_pixel(box.min()) * scale;
  const Eigen::Vector2d b = canvas.city_to_pixel(box.max()) * scale;
  const auto clampi = [&](double v) {
    return static_cast<int>(std::lround(std::clamp(v, -1.0, tile.cols + 1.0)));
  };
  cv::rectangle(tile, cv::Point(clampi(std::min(a.x(), b.x())) - 3, clampi(std::min(a.y(), b.y())) - 3),
                cv::Point(clampi(std::max(a.x(), b.x())) + 3, clampi(std::max(a.y(), b.y())) + 3), kMagenta,
                2, cv::LINE_8);
}

void caption(cv::Mat& tile, const std::string& text, int row) {
  cv::putText(tile, text, cv::Point(6, 18 + 18 * row), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(255, 255, 0), 1, cv::LINE_8);
}

}  // namespace

cv::Mat contact_sheet(const cv::Mat& positive, const std::vector<Perturbation>& perturbations,
                      const std::vector<cv::Mat>& negatives, const BevCanvas& canvas, int tile_px) {
  std::vector<cv::Mat> tiles;
  tiles.push_back(tile_of(positive, tile_px));
  caption(tiles.back(), "no_change", 0);
  for (std::size_t i = 0; i < perturbations.size(); ++i) {
    const Perturbation& p = perturbations[i];
    cv::Mat tile;
    if (p.ok && i < negatives.size() && !negatives[i].empty()) {
      tile = tile_of(negatives[i], tile_px);
      outline_box(tile, p.change_box, canvas);
    } else {
      tile = cv::Mat(tile_px, tile_px, CV_8UC3, cv::Scalar(40, 40, 40));
      caption(tile, "impossible:", 1);
      caption(tile, p.reason, 2);
    }
    caption(tile, std::string(tbv::to_string(p.type)), 0);
    tiles.push_back(tile);
  }
  cv::Mat sheet;
  cv::hconcat(tiles, sheet);
  return sheet;
}

}  // namespace tbv
