#include "corpus/corpus_report.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/manifest.h"
#include "core/stage_outputs.h"
#include "core/tool_cli.h"
#include "core/version.h"
#include "formats/image_io.h"
#include "log/ingest_shard.h"
#include "map/change_type.h"
#include "render/bev_canvas.h"

namespace tbv {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const cv::Scalar kMagenta(255, 0, 255);

/// An image as a 3-channel tile of `size`.
cv::Mat tile_from(cv::Mat image, cv::Size size) {
  if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2RGB);
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_RGBA2RGB);
  cv::Mat tile;
  cv::resize(image, tile, size, 0, 0, cv::INTER_AREA);
  return tile;
}

/// The tile of a missing output (an impossible or invisible change).
cv::Mat dark_tile(cv::Size size) {
  return cv::Mat(size, CV_8UC3, cv::Scalar(40, 40, 40));
}

/// The image file scaled to `size` (a dark tile when the file does not exist).
cv::Mat tile_of(const fs::path& file, cv::Size size) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return dark_tile(size);
  return tile_from(image::read_image(file), size);
}

cv::Mat tile_of(const fs::path& file, int tile_px) {
  return tile_of(file, cv::Size(tile_px, tile_px));
}

void caption(cv::Mat& tile, const std::string& text) {
  cv::rectangle(tile, cv::Point(0, 0), cv::Point(tile.cols, 18), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(tile, text, cv::Point(4, 13), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
}

/// Outlines a sidecar's change_box [xmin, ymin, xmax, ymax] (city metres) on a tile.
void outline_change(cv::Mat& tile, const json& box, const BevCanvas& canvas) {
  if (!box.is_array() || box.size() != 4) return;
  const double scale = static_cast<double>(tile.cols) / canvas.size_px();
  const Eigen::Vector2d a = canvas.city_to_pixel({box[0].get<double>(), box[1].get<double>()}) * scale;
  const Eigen::Vector2d b = canvas.city_to_pixel({box[2].get<double>(), box[3].get<double>()}) * scale;
  const auto px = [&](double v) {
    return static_cast<int>(std::lround(std::clamp(v, -2.0, tile.cols + 2.0)));
  };
  cv::rectangle(tile, cv::Point(px(std::min(a.x(), b.x())) - 3, px(std::min(a.y(), b.y())) - 3),
                cv::Point(px(std::max(a.x(), b.x())) + 3, px(std::max(a.y(), b.y())) + 3), kMagenta, 2);
}

/// Outlines on a tile the bounding box of the pixels where two full-size renderings differ (the
/// ego-view has no change box in image space; the difference is exactly what the change drew).
void outline_difference(cv::Mat& tile, const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return;
  cv::Mat diff, mask;
  cv::absdiff(a, b, diff);
  cv::cvtColor(diff, mask, cv::COLOR_RGB2GRAY);
  const cv::Rect box = cv::boundingRect(mask > 0);
  if (box.area() == 0) return;
  const double sx = static_cast<double>(tile.cols) / a.cols, sy = static_cast<double>(tile.rows) / a.rows;
  cv::rectangle(tile, cv::Point(static_cast<int>(box.x * sx) - 3, static_cast<int>(box.y * sy) - 3),
                cv::Point(static_cast<int>((box.x + box.width) * sx) + 3,
                          static_cast<int>((box.y + box.height) * sy) + 3),
                kMagenta, 2);
}

struct FrameRef {
  std::string log_id;
  ShardFrame frame;
};

/// Up to n frames spread evenly over all frames of the successful logs.
std::vector<FrameRef> pick_frames(const fs::path& out_root, const json& manifest, int n) {
  std::vector<FrameRef> all;
  for (const auto& log : manifest["logs"]) {
    if (log["status"] != "ok") continue;
    const std::string id = log["log_id"];
    for (const auto& frame : load_ingest_shard(out_root / id / "ingest").frames) all.push_back({id, frame});
  }
  std::vector<FrameRef> picked;
  if (all.empty() || n <= 0) return picked;
  const std::size_t count = std::min<std::size_t>(static_cast<std::size_t>(n), all.size());
  for (std::size_t i = 0; i < count; ++i) picked.push_back(all[(2 * i + 1) * all.size() / (2 * count)]);
  return picked;
}

cv::Mat frame_row(const fs::path& out_root, const FrameRef& ref, const fs::path& bev_sensor, int tile_px) {
  const fs::path log_out = out_root / ref.log_id;
  const std::string ts = std::to_string(ref.frame.timestamp_ns);
  std::vector<cv::Mat> tiles;
  cv::Mat sensor = tile_of(bev_sensor, tile_px);
  cv::Mat map = tile_of(log_out / "rasterize" / (ts + ".map.png"), tile_px);
  cv::Mat blend;
  cv::addWeighted(sensor, 0.5, map, 0.5, 0.0, blend);
  caption(sensor, "sensor " + ts);
  caption(map, "map (no_change)");
  caption(blend, "50% blend");
  tiles = {sensor, map, blend};
  const BevCanvas canvas(Eigen::Vector2d(ref.frame.city_SE3_ego.tx, ref.frame.city_SE3_ego.ty));
  for (ChangeType type : kAllVariants) {
    if (type == ChangeType::NoChange) continue;
    const std::string name(to_string(type));
    const fs::path sidecar_path = log_out / "perturb" / (ts + "." + name + ".json");
    cv::Mat tile = tile_of(log_out / "perturb" / (ts + "." + name + ".map.png"), tile_px);
    std::error_code ec;
    if (fs::exists(sidecar_path, ec)) {
      const json sidecar = json::parse(read_file(sidecar_path));
      if (sidecar.value("status", "") == "ok")
        outline_change(tile, sidecar.value("change_box", json()), canvas);
    }
    caption(tile, name);
    tiles.push_back(tile);
  }
  cv::Mat row;
  cv::hconcat(tiles, row);
  return row;
}

/// The frame's ego-view row (camera image | map | blend | the gated negatives), tiles as wide
/// as the BEV row's and as tall as the camera's aspect needs; empty when the frame has none.
cv::Mat ego_frame_row(const fs::path& out_root, const FrameRef& ref, int tile_px) {
  const fs::path dir = out_root / ref.log_id / "egoview";
  const std::string ts = std::to_string(ref.frame.timestamp_ns);
  std::error_code ec;
  if (!fs::exists(dir / (ts + ".ego_sensor.jpg"), ec)) return {};
  const cv::Mat camera_image = image::read_image(dir / (ts + ".ego_sensor.jpg"));
  const cv::Size size(tile_px, static_cast<int>(std::lround(static_cast<double>(tile_px) * camera_image.rows /
                                                            camera_image.cols)));
  const cv::Mat positive = image::read_image(dir / (ts + ".ego_map.png"));
  cv::Mat sensor = tile_from(camera_image, size);
  cv::Mat map = tile_from(positive, size);
  cv::Mat blend = image::blend_map_over_image(sensor, map);
  caption(sensor, "front camera " + ts);
  caption(map, "ego map (no_change)");
  caption(blend, "blend");
  std::vector<cv::Mat> tiles = {sensor, map, blend};
  for (ChangeType type : kAllVariants) {
    if (type == ChangeType::NoChange) continue;
    const std::string name(to_string(type));
    const fs::path negative_path = dir / (ts + "." + name + ".ego_map.png");
    cv::Mat tile = dark_tile(size);
    if (fs::exists(negative_path, ec)) {
      const cv::Mat negative = image::read_image(negative_path);
      tile = tile_from(negative, size);
      outline_difference(tile, positive, negative);
    }
    caption(tile, name);
    tiles.push_back(tile);
  }
  cv::Mat row;
  cv::hconcat(tiles, row);
  return row;
}

std::string html_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string table(const std::vector<std::pair<std::string, std::string>>& rows, const std::string& head1,
                  const std::string& head2) {
  std::string html = "<table><tr><th>" + head1 + "</th><th>" + head2 + "</th></tr>\n";
  for (const auto& [k, v] : rows)
    html += "<tr><td>" + html_escape(k) + "</td><td>" + html_escape(v) + "</td></tr>\n";
  return html + "</table>\n";
}

std::string html_page(const json& manifest, const json& accuracy, const std::vector<std::string>& thumbs) {
  const json& counts = manifest["counts"];
  std::vector<std::pair<std::string, std::string>> overview = {
      {"logs ok", std::to_string(counts["logs_ok"].get<int>())},
      {"logs failed", std::to_string(counts["logs_failed"].get<int>())},
      {"frames", std::to_string(counts["frames"].get<int>())},
      {"samples (frame, view)", std::to_string(counts["samples"].get<int>())},
      {"examples (frame, view, variant)", std::to_string(counts.value("examples", 0))},
      {"shards", std::to_string(manifest["shards"].size())}};
  std::vector<std::pair<std::string, std::string>> yields;
  for (const auto& [view, view_yields] : manifest["yields"].items())
    for (const auto& [variant, row] : view_yields["corpus"].items())
      yields.emplace_back(view + " " + variant,
                          fmt::format("{} ({:.1f} % of frames)", row["examples"].get<int>(),
                                      100.0 * row["share_of_frames"].get<double>()));
  std::string html =
      "<!doctype html><html><head><meta charset=\"utf-8\"><title>tbvgen corpus report</title>"
      "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin:1em 0}"
      "td,th{border:1px solid #ccc;padding:4px "
      "10px;text-align:left}img{max-width:100%}</style></head><body>\n"
      "<h1>tbvgen corpus report</h1>\n<p>tool version " +
      manifest["tool_version"].get<std::string>() + ", config " +
      manifest["config_hash"].get<std::string>().substr(0, 12) + "</p>\n<h2>Corpus</h2>\n" +
      table(overview, "what", "count") + "<h2>Yields</h2>\n" +
      table(yields, "view and variant", "frames where it exists");
  if (!accuracy.is_null()) {
    std::vector<std::pair<std::string, std::string>> rows;
    for (const auto& [k, v] : accuracy.items())
      if (v.is_number()) rows.emplace_back(k, fmt::format("{:.4g}", v.get<double>()));
    html += "<h2>Geometric accuracy (simulated logs, tbv-accuracy)</h2>\n" + table(rows, "figure", "value");
  }
  if (!manifest["failed_logs"].empty()) {
    std::vector<std::pair<std::string, std::string>> rows;
    for (const auto& f : manifest["failed_logs"]) rows.emplace_back(f["log_id"], f["error"]);
    html += "<h2>Failed logs</h2>\n" + table(rows, "log", "error");
  }
  html +=
      "<h2>Frames</h2>\n<p>BEV: sensor | map | blend | the six negatives (change outlined in magenta); "
      "below it, when the corpus has the ego-view: front camera | ego map | blend | the negatives that pass "
      "the ego-view gate (what the change redrew outlined in magenta)</p>\n";
  for (const auto& t : thumbs) html += "<p><img src=\"" + t + "\" alt=\"" + t + "\"></p>\n";
  return html + "</body></html>\n";
}

}  // namespace

void write_corpus_report(const fs::path& out_root, const ReportOptions& options) {
  const fs::path manifest_path = out_root / "manifest.json";
  json manifest;
  try {
    manifest = json::parse(read_file(manifest_path));
  } catch (const json::exception& e) {
    fail(manifest_path.string(), "malformed JSON: {}", e.what());
  }
  json accuracy;
  std::error_code ec;
  if (fs::exists(out_root / "accuracy.json", ec))
    accuracy = json::parse(read_file(out_root / "accuracy.json"));
  if (accuracy.is_object() && accuracy.contains("mean")) accuracy = accuracy["mean"];

  const fs::path report = out_root / "report";
  std::vector<cv::Mat> rows;
  std::vector<std::string> thumbs;
  for (const FrameRef& ref : pick_frames(out_root, manifest, options.frames)) {
    // A corpus of one viewpoint has only that row.
    std::vector<cv::Mat> views;
    std::error_code ec;
    // The orthoimage as tbv-ortho wrote it (jpg or png, core/stage_outputs.h); a corpus without
    // the BEV view has no ortho record.
    const fs::path ortho_dir = out_root / ref.log_id / "ortho";
    if (fs::exists(record_path(ortho_dir), ec))
      if (const auto bev_sensor = StageOutputs(ortho_dir).find(ref.frame.timestamp_ns, "sensor"))
        views.push_back(frame_row(out_root, ref, *bev_sensor, options.tile_px));
    if (cv::Mat ego = ego_frame_row(out_root, ref, options.tile_px); !ego.empty()) views.push_back(ego);
    if (views.empty()) continue;
    rows.emplace_back();
    cv::vconcat(views, rows.back());
    const std::string name = "thumbs/" + ref.log_id + "_" + std::to_string(ref.frame.timestamp_ns) + ".jpg";
    image::write_jpeg(report / name, rows.back(), 85);
    thumbs.push_back(name);
  }
  if (!rows.empty()) {
    cv::Mat sheet;
    cv::vconcat(rows, sheet);
    image::write_png(report / "contact_sheet.png", sheet, 3);
  }
  write_file_atomic(report / "index.html", html_page(manifest, accuracy, thumbs));
}

int run_report_main(int argc, char** argv) {
  ToolCli cli(
      {"tbv-report",
       "Writes OUT/report/: a contact sheet of a few frames (sensor | map | blend | the six negatives "
       "with the change outlined, and the same in the ego-view when the corpus has it) and index.html "
       "with the corpus counts, yields and accuracy figures.",
       {},
       false});
  std::string out_root;
  ReportOptions options;
  cli.app().add_option("--out", out_root, "The corpus output root (holds manifest.json)")->required();
  cli.app().add_option("--frames", options.frames, "Frames on the contact sheet")->check(CLI::Range(1, 50));
  cli.app()
      .add_option("--tile-px", options.tile_px, "Size of each tile in pixels")
      ->check(CLI::Range(64, 2001));
  cli.app().footer(
      "Exit status: 0 on success, 1 when the corpus cannot be read, 2 on usage errors, 3 when "
      "the report cannot be written.");
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    write_corpus_report(out_root, options);
    spdlog::info("wrote {}", (fs::path(out_root) / "report" / "index.html").string());
    return kExitOk;
  });
}

}  // namespace tbv
