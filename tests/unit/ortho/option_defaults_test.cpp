// Two structs below the config layer keep defaults of their own, so code that never reads a
// config (tests, tools) can build them: the ingest settings (log/ingest_shard.h, in nanoseconds)
// and the Draco options (formats/draco_mesh.h). They must equal the declared defaults
// (core/option_table.cpp) that the stages read.
#include <gtest/gtest.h>

#include "core/config.h"
#include "formats/draco_mesh.h"
#include "log/ingest_stage.h"
#include "ortho/groundmesh_stage.h"

namespace tbv {
namespace {

TEST(OptionDefaults, IngestSettingsEqualTheDeclaredDefaults) {
  const IngestOptions declared = IngestOptions::from_config(Config());
  EXPECT_EQ(declared.settings, IngestSettings{});
  EXPECT_EQ(declared.required_cameras.size(), 7u);
}

TEST(OptionDefaults, DracoOptionsEqualTheDeclaredDefaults) {
  const DracoOptions declared = GroundMeshOptions::from_config(Config()).draco;
  const DracoOptions library;
  EXPECT_EQ(declared.position_bits, library.position_bits);
  EXPECT_EQ(declared.max_error_m, library.max_error_m);
  EXPECT_EQ(declared.encoding_speed, library.encoding_speed);
  EXPECT_EQ(declared.decoding_speed, library.decoding_speed);
  EXPECT_EQ(declared.method, library.method);
}

}  // namespace
}  // namespace tbv
