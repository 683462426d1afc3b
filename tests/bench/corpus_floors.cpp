// tbv-bench-floors: the floors of `make bench-corpus`, measured on the same logs and outputs as the
// stages, on one thread (CPU seconds of this thread):
//   decode  every camera JPEG the BEV loop casts (ingest's cast sweeps), at ortho's decode scale;
//   raster  the depth buffer alone of the same images: the ground mesh rasterised into each image
//           (ortho/mesh_view.h, what tbv-ortho's cast does before it uses the hits);
//   cast    Embree coherent 16-ray packets (4 x 4 pixels) of the same images' pixel rays against
//           the log's ground mesh, nothing done with the hits: what casting the rays one by one
//           would cost, for comparison;
//   encode  each stage's image outputs encoded again from their decoded pixels as the stage
//           encodes them: ortho (sensor JPEG + valid PNG), rasterize (map PNGs), perturb (the
//           negatives' map PNGs, each through a png::BandedEncoder of the positive, so only the
//           row bands its change reached are deflated), egoview (the positive ego map PNG, the
//           negatives' as perturb's).
//
//   tbv-bench-floors --config CONFIG --out OUT LOG_DIR...
// prints one JSON object per log on stdout.
#include <CLI/CLI.hpp>
#include <embree3/rtcore.h>
#include <nlohmann/json.hpp>

#include <ctime>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/files.h"
#include "core/tool_cli.h"
#include "formats/image_io.h"
#include "formats/png_writer.h"
#include "log/ingest_shard.h"
#include "ortho/embree_scene.h"
#include "ortho/ground_mesh.h"
#include "ortho/mesh_view.h"
#include "ortho/ortho_renderer.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct CastImage {
  PinholeCamera camera;  // for the decoded size
  SE3 city_SE3_camera;
};

// Casts every pixel ray of `image` in 4 x 4 packets, tile by tile (32 x 32), as the renderers do.
std::size_t cast_packets(const EmbreeScene& scene, const CastImage& image, float max_range) {
  const PinholeCamera& camera = image.camera;
  const Eigen::Matrix3f R = image.city_SE3_camera.rotation().cast<float>();
  const Eigen::Vector3f o = scene.to_local(image.city_SE3_camera.translation());
  float sink = 0.0f;
  for (int r0 = 0; r0 < camera.height(); r0 += 32)
    for (int c0 = 0; c0 < camera.width(); c0 += 32)
      for (int row = r0; row < std::min(r0 + 32, camera.height()); row += 4)
        for (int col = c0; col < std::min(c0 + 32, camera.width()); col += 4) {
          alignas(64) int valid[16];
          alignas(64) RTCRayHit16 rh;
          for (int k = 0; k < 16; ++k) {
            const int i = col + k % 4, j = row + k / 4;
            valid[k] = (i < camera.width() && j < camera.height()) ? -1 : 0;
            const Eigen::Vector3f d =
                (R * camera.pixel_ray(std::min(i, camera.width() - 1), std::min(j, camera.height() - 1))
                         .normalized()
                         .cast<float>());
            rh.ray.org_x[k] = o.x();
            rh.ray.org_y[k] = o.y();
            rh.ray.org_z[k] = o.z();
            rh.ray.dir_x[k] = d.x();
            rh.ray.dir_y[k] = d.y();
            rh.ray.dir_z[k] = d.z();
            rh.ray.tnear[k] = 0.01f;
            rh.ray.tfar[k] = max_range;
            rh.ray.mask[k] = 0xFFFFFFFFu;
            rh.ray.flags[k] = 0;
            rh.ray.time[k] = 0.0f;
            rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          }
          RTCIntersectContext context;
          rtcInitIntersectContext(&context);
          context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
          rtcIntersect16(valid, scene.handle(), &context, &rh);
          sink += rh.ray.tfar[0];
        }
  volatile float keep = sink;
  (void)keep;
  return static_cast<std::size_t>(camera.width()) * static_cast<std::size_t>(camera.height());
}

// The nearest surface through every pixel of `image`, in bands of 16 rows as tbv-ortho does.
void rasterise(const TriangleMesh& mesh, const CastImage& image, const OrthoOptions& options) {
  const MeshView view(mesh, image.camera, image.city_SE3_camera, options.min_range_m, options.max_range_m);
  constexpr int kBand = 16;
  std::vector<PixelSurface> band(static_cast<std::size_t>(kBand) * static_cast<std::size_t>(view.width()));
  double sink = 0.0;
  for (int row0 = 0; row0 < view.height(); row0 += kBand) {
    view.nearest_surfaces(row0, std::min(view.height(), row0 + kBand), band.data());
    sink += band[0].t;
  }
  volatile double keep = sink;
  (void)keep;
}

std::vector<fs::path> files_ending(const fs::path& dir, const std::string& suffix) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// CPU seconds to encode the decoded `files` again (PNG at `png_level`, JPEG at `quality`).
double encode_cpu_s(const std::vector<fs::path>& files, int jpeg_quality, int png_level = 1) {
  double total = 0.0;
  for (const fs::path& file : files) {
    const bool png = file.extension() == ".png";
    const cv::Mat pixels = png && file.string().find(".valid.") != std::string::npos
                               ? image::read_gray_png(file)
                               : image::read_image(file);
    const double start = thread_cpu_s();
    const std::size_t bytes =
        png ? image::encode_png(pixels, png_level).size() : image::encode_jpeg(pixels, jpeg_quality).size();
    total += thread_cpu_s() - start;
    volatile std::size_t keep = bytes;
    (void)keep;
  }
  return total;
}

// The positives <ts><suffix> of `dir` (no change name between the timestamp and the suffix).
std::vector<fs::path> positives(const fs::path& dir, const std::string& suffix) {
  std::vector<fs::path> out;
  for (const fs::path& file : files_ending(dir, suffix)) {
    const std::string name = file.filename().string();
    if (name.substr(0, name.size() - suffix.size()).find('.') == std::string::npos) out.push_back(file);
  }
  return out;
}

// CPU seconds to encode the negatives <ts>.<change><suffix> of `negatives_dir` again as their
// stage does: with a png::BandedEncoder of the frame's positive (<ts><suffix> of
// `positives_dir`), which deflates only the row bands a change reached.
double banded_encode_cpu_s(const fs::path& positives_dir, const fs::path& negatives_dir,
                           const std::string& suffix, int png_level) {
  const std::vector<fs::path> negatives = files_ending(negatives_dir, suffix);
  double total = 0.0;
  for (const fs::path& positive : positives(positives_dir, suffix)) {
    const std::string name = positive.filename().string();
    const std::string prefix = name.substr(0, name.size() - suffix.size()) + ".";
    std::vector<cv::Mat> frame_negatives;
    for (const fs::path& n : negatives)
      if (n.filename().string().rfind(prefix, 0) == 0) frame_negatives.push_back(image::read_image(n));
    if (frame_negatives.empty()) continue;
    const cv::Mat base = image::read_image(positive);
    const double start = thread_cpu_s();
    const png::BandedEncoder encoder(base, png::EncodeOptions{.level = png_level});
    std::size_t bytes = 0;
    for (const cv::Mat& n : frame_negatives) bytes += encoder.encode(n).size();
    total += thread_cpu_s() - start;
    volatile std::size_t keep = bytes;
    (void)keep;
  }
  return total;
}

nlohmann::json floors_of_log(const fs::path& log_dir, const fs::path& out, const Config& config) {
  const std::string log_id = log_dir.filename().string();
  const fs::path root = out / log_id;
  const IngestShard shard = load_ingest_shard(root / "ingest");
  const OrthoOptions options = OrthoOptions::from_config(config);
  const double resolution = config.get_or<double>("bev.resolution_m_per_px", 0.02);

  // decode + cast: every image of every cast sweep, as tbv-ortho reads them.
  const fs::path mesh_dir = root / "groundmesh";
  const nlohmann::json mesh_record = nlohmann::json::parse(read_file(mesh_dir / "mesh.json"));
  const TriangleMesh mesh = load_ground_mesh(mesh_dir / "mesh.drc", mesh_record.at("cell_m").get<double>());
  const EmbreeScene scene(mesh);
  double decode_s = 0.0, raster_s = 0.0, cast_s = 0.0;
  std::size_t images = 0, rays = 0;
  for (const ShardSweep& sweep : shard.sweeps) {
    if (!sweep.is_cast) continue;
    for (const auto& [camera_name, shard_image] : sweep.images) {
      if (!shard_image) continue;
      const PinholeCamera full = shard.camera(camera_name);
      const int scale =
          options.decode_scale > 0 ? options.decode_scale : decode_scale_for(full, options, resolution);
      const std::string bytes = read_file(log_dir / shard_image->path);
      double start = thread_cpu_s();
      const cv::Mat rgb = image::decode_jpeg(bytes, shard_image->path, scale);
      decode_s += thread_cpu_s() - start;
      const CastImage cast{full.scaled(static_cast<double>(rgb.cols) / full.width()),
                           shard.city_SE3_ego(shard_image->timestamp_ns) * full.ego_SE3_camera()};
      start = thread_cpu_s();
      rasterise(mesh, cast, options);
      raster_s += thread_cpu_s() - start;
      start = thread_cpu_s();
      rays += cast_packets(scene, cast, static_cast<float>(options.max_range_m));
      cast_s += thread_cpu_s() - start;
      ++images;
    }
  }

  const int quality = options.jpeg_quality;
  nlohmann::json encode = {
      {"ortho_cpu_s", encode_cpu_s(files_ending(root / "ortho", ".sensor.jpg"), quality) +
                          encode_cpu_s(files_ending(root / "ortho", ".valid.png"), quality)},
      {"rasterize_cpu_s",
       encode_cpu_s(files_ending(root / "rasterize", ".map.png"), quality, png::kFlatRasterLevel)},
      {"perturb_cpu_s",
       banded_encode_cpu_s(root / "rasterize", root / "perturb", ".map.png", png::kFlatRasterLevel)},
      {"egoview_cpu_s", encode_cpu_s(positives(root / "egoview", ".ego_map.png"), quality) +
                            banded_encode_cpu_s(root / "egoview", root / "egoview", ".ego_map.png", 1)}};
  return {{"log_id", log_id},         {"frames", shard.frames.size()},
          {"images", images},         {"rays", rays},
          {"decode_cpu_s", decode_s}, {"raster_cpu_s", raster_s},
          {"cast_cpu_s", cast_s},     {"encode", encode}};
}

}  // namespace
}  // namespace tbv

int main(int argc, char** argv) {
  tbv::ToolCli cli({"tbv-bench-floors",
                    "The floors of make bench-corpus: decode, rasterisation, Embree casting and encode of a "
                    "run's logs, one thread",
                    {"bev", "ortho"},
                    false});
  std::string out;
  std::vector<std::string> logs;
  cli.app().add_option("--out", out, "The run's OUT directory")->required()->check(CLI::ExistingDirectory);
  cli.app().add_option("logs", logs, "Raw log folders")->required()->check(CLI::ExistingDirectory);
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    for (const std::string& log : logs)
      std::cout << tbv::floors_of_log(std::filesystem::path(log), out, cli.config()).dump() << "\n";
    return tbv::kExitOk;
  });
}
