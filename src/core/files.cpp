#include "core/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

namespace chdqn {
namespace fs = std::filesystem;

namespace {
[[noreturn]] void io_error(const fs::path& path, const char* what) {
  throw std::runtime_error(fmt::format("{}: {}: {}", path.string(), what, std::strerror(errno)));
}
}  // namespace

void fsync_path(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) io_error(path, "cannot open for fsync");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) io_error(path, "fsync failed");
}

void atomic_rename(const fs::path& from, const fs::path& to) {
  if (std::rename(from.c_str(), to.c_str()) != 0) io_error(to, "rename failed");
  fsync_path(to.has_parent_path() ? to.parent_path() : fs::path("."));
}

void write_file_synced(const fs::path& path, const std::string& content) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) io_error(path, "cannot create");
  const bool ok = std::fwrite(content.data(), 1, content.size(), f) == content.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  int err = errno;
  const bool closed = std::fclose(f) == 0;
  if (ok && !closed) err = errno;
  if (!ok || !closed) {
    std::error_code ec;
    fs::remove(path, ec);
    errno = err;
    io_error(path, "write failed");
  }
}

void atomic_write(const fs::path& path, const std::string& content) {
  const fs::path tmp = path.string() + ".tmp";
  write_file_synced(tmp, content);
  try {
    atomic_rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open file", path.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CsvFile::CsvFile(const fs::path& path, const std::string& header, int64_t truncate_to)
    : path_(path) {
  if (truncate_to >= 0) {
    const auto size = fs::exists(path) ? static_cast<int64_t>(fs::file_size(path)) : 0;
    if (size < truncate_to) {
      throw std::runtime_error(
          fmt::format("{}: {} bytes, but its checkpoint recorded {} (the file was cut or replaced)",
                      path.string(), size, truncate_to));
    }
    if (fs::exists(path)) fs::resize_file(path, static_cast<std::uintmax_t>(truncate_to));
  }
  const bool fresh = !fs::exists(path) || fs::file_size(path) == 0;
  file_ = std::fopen(path.c_str(), "ab");
  if (file_ == nullptr) io_error(path, "cannot open for appending");
  if (fresh) row(header);
}

CsvFile::~CsvFile() {
  if (file_ != nullptr) std::fclose(file_);
}

CsvFile::CsvFile(CsvFile&& other) noexcept : path_(std::move(other.path_)), file_(other.file_) {
  other.file_ = nullptr;
}

CsvFile& CsvFile::operator=(CsvFile&& other) noexcept {
  if (this != &other) {
    if (file_ != nullptr) std::fclose(file_);
    path_ = std::move(other.path_);
    file_ = other.file_;
    other.file_ = nullptr;
  }
  return *this;
}

void CsvFile::row(const std::string& line) {
  if (std::fputs(line.c_str(), file_) < 0 || std::fputc('\n', file_) == EOF ||
      std::fflush(file_) != 0) {
    io_error(path_, "write failed");
  }
}

int64_t CsvFile::bytes() const { return static_cast<int64_t>(std::ftell(file_)); }

void CsvFile::sync() {
  if (std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0) io_error(path_, "fsync failed");
}

}  // namespace chdqn
