#pragma once
// The corpus report behind `make demo`: a contact sheet of a few frames (sensor | map | 50 %
// blend | the six negatives with the change outlined) and a small HTML page with the corpus
// counts, yields, accuracy figures (when tbv-accuracy wrote OUT/accuracy.json) and thumbnails.
// It only reads what the stages wrote; nothing in the corpus depends on it.
#include <filesystem>
#include <string>

namespace tbv {

struct ReportOptions {
  int frames = 3;     // rows of the contact sheet (frames spread over the corpus)
  int tile_px = 300;  // each image downscaled to this size
};

/// Writes OUT/report/contact_sheet.png, OUT/report/index.html and OUT/report/thumbs/*.jpg.
/// Throws tbv::Error when OUT/manifest.json is missing or unreadable.
void write_corpus_report(const std::filesystem::path& out_root, const ReportOptions& options);

int run_report_main(int argc, char** argv);

}  // namespace tbv
