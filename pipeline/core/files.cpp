#include "core/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/error.h"

namespace tbv {
namespace {

std::string errno_text() {
  return std::strerror(errno);
}

void write_all(int fd, const char* data, std::size_t size, const fs::path& path) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(path.string(), "cannot write: {}", errno_text());
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

}  // namespace

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "cannot open for reading");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) fail(path.string(), "cannot determine the file size");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.seekg(0, std::ios::beg);
  if (size > 0 && !in.read(bytes.data(), size)) fail(path.string(), "read error");
  return bytes;
}

fs::path temporary_sibling(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  const std::string name = fmt::format(".{}.tmp-{}-{}", path.filename().string(), ::getpid(), counter++);
  return path.parent_path() / name;
}

void fsync_directory(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail(dir.string(), "cannot open directory for fsync: {}", errno_text());
  ::fsync(fd);  // best effort: some file systems refuse fsync on directories
  ::close(fd);
}

void write_file_atomic(const fs::path& path, std::string_view bytes) {
  AtomicFileWriter writer(path);
  writer.write(bytes);
  writer.commit();
}

AtomicFileWriter::AtomicFileWriter(fs::path path) : path_(std::move(path)) {
  if (!path_.parent_path().empty()) {
    std::error_code ec;
    fs::create_directories(path_.parent_path(), ec);
    if (ec) fail(path_.parent_path().string(), "cannot create directory: {}", ec.message());
  }
  temp_ = temporary_sibling(path_);
  fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) fail(path_.string(), "cannot create temporary file: {}", errno_text());
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFileWriter::write(std::string_view bytes) {
  TBV_CHECK(!committed_ && fd_ >= 0, path_.string(), "write after commit");
  write_all(fd_, bytes.data(), bytes.size(), path_);
  written_ += bytes.size();
}

void AtomicFileWriter::write(std::span<const std::uint8_t> bytes) {
  write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void AtomicFileWriter::commit() {
  TBV_CHECK(!committed_ && fd_ >= 0, path_.string(), "commit called twice");
  if (::fsync(fd_) != 0) fail(path_.string(), "fsync failed: {}", errno_text());
  if (::close(fd_) != 0) {
    fd_ = -1;
    fail(path_.string(), "close failed: {}", errno_text());
  }
  fd_ = -1;
  if (::rename(temp_.c_str(), path_.c_str()) != 0)
    fail(path_.string(), "cannot rename into place: {}", errno_text());
  committed_ = true;
  fsync_directory(path_.parent_path());
}

}  // namespace tbv
