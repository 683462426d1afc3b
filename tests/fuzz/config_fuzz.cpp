// Fuzzes the config loader (YAML -> canonical JSON, dotted-key queries, section hashes) and the
// config readers every stage calls first (whole-config validation against the declared options,
// declared readers): any input must load or throw tbv::Error, never crash.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/bad_images.h"
#include "core/config.h"
#include "core/error.h"
#include "core/options.h"
#include "core/viewpoint.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const tbv::Config config = tbv::Config::from_yaml(text, "fuzz.yaml");
    // The canonical form is stable: hashing twice, or a reload of its own JSON, agrees.
    if (config.hash() != config.hash()) std::abort();
    const tbv::Config again = tbv::Config::from_yaml(config.json().dump(), "again.yaml");
    if (again.hash() != config.hash()) std::abort();
    config.hash_of({"ingest", "bev", "ortho", "images"});
    for (const char* key : {"ingest.frame_spacing_m", "bev.resolution_m_per_px", "ortho.decode_scale"}) {
      try {
        config.get_or<double>(key, 1.0);
        config.positive_or(key, 1.0);
      } catch (const tbv::Error&) {
      }
    }
    // The whole-config validation every program runs first, and the declared readers.
    try {
      tbv::validate_config(config);
    } catch (const tbv::Error&) {
    }
    for (const char* key : {"ortho.max_range_m", "ingest.required_cameras", "shard.max_bytes_per_shard"}) {
      try {
        (void)config.option_value(key);
      } catch (const tbv::Error&) {
      }
    }
    try {
      tbv::bad_image_policy(config);
    } catch (const tbv::Error&) {
    }
    tbv::viewpoint_of(config);
  } catch (const tbv::Error&) {
    // Rejected input.
  }
  return 0;
}
