#include "core/files.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "test_support.h"

namespace tbv {
namespace {

TEST(Files, AtomicWriteCreatesParentsAndReplaces) {
  testing::ScratchDir dir;
  const auto path = dir / "a/b/c.txt";
  write_file_atomic(path, "first");
  EXPECT_EQ(read_file(path), "first");
  write_file_atomic(path, "second, longer");
  EXPECT_EQ(read_file(path), "second, longer");
  // No temporary siblings remain.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(path.parent_path())) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(Files, UncommittedWriterLeavesNothing) {
  testing::ScratchDir dir;
  const auto path = dir / "x.bin";
  {
    AtomicFileWriter writer(path);
    writer.write(std::string_view("partial"));
    EXPECT_EQ(writer.bytes_written(), 7u);
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(Files, ReadMissingFileNamesThePath) {
  testing::ScratchDir dir;
  try {
    read_file(dir / "missing.json");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

}  // namespace
}  // namespace tbv
