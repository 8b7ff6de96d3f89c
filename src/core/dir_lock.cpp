#include "core/dir_lock.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

#include <fmt/format.h>

namespace chdqn {
namespace fs = std::filesystem;

namespace {

std::string read_pid(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof(buf) - 1, 0);
  std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) return "";
  return pid;
}

// The holder writes its pid just after taking the lock: a writer refused in that instant waits
// a moment for it.
std::string read_holder(int fd) {
  for (int i = 0; i < 100; ++i) {
    if (const std::string pid = read_pid(fd); !pid.empty()) return "pid " + pid;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return "another process";
}

// Whether `fd` is still the file at `path` (not unlinked or replaced since it was opened).
bool is_file_at(int fd, const fs::path& path) {
  struct stat a {};
  struct stat b {};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev &&
         a.st_ino == b.st_ino;
}

}  // namespace

std::optional<DirLock> DirLock::try_acquire(const fs::path& dir, std::string* holder) {
  const fs::path file = dir / kFileName;
  for (int attempt = 0;; ++attempt) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) {
      throw std::runtime_error(
          fmt::format("{}: cannot create folder: {}", dir.string(), ec.message()));
    }
    // O_NOFOLLOW, and a regular file with one name: the pid is written into the lock file, so
    // one that is a symbolic or hard link to another file would overwrite that file.
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) {
      const int err = errno;
      if (err == ELOOP) {
        throw std::runtime_error(fmt::format(
            "{}: the lock file is a symbolic link; it must be a plain file (remove the link)",
            file.string()));
      }
      throw std::runtime_error(
          fmt::format("{}: cannot open lock file: {}", file.string(), std::strerror(err)));
    }
    if (struct stat st{}; ::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_nlink > 1) {
      ::close(fd);
      throw std::runtime_error(fmt::format(
          "{}: the lock file is not a plain file of its own ({}); remove it", file.string(),
          S_ISREG(st.st_mode) ? "it has another name, a hard link" : "not a regular file"));
    }
    struct flock fl {};
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    if (::fcntl(fd, F_OFD_SETLK, &fl) != 0) {
      const int err = errno;
      if (holder != nullptr && (err == EAGAIN || err == EACCES)) *holder = read_holder(fd);
      ::close(fd);
      if (err == EAGAIN || err == EACCES) return std::nullopt;
      throw std::runtime_error(
          fmt::format("{}: cannot lock: {}", file.string(), std::strerror(err)));
    }
    if (!is_file_at(fd, file)) {  // its holder removed it between our open and lock
      ::close(fd);
      if (attempt < 100) continue;
      throw std::runtime_error(
          fmt::format("{}: cannot lock: the lock file keeps being replaced", file.string()));
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
      // The lock is held; only the holder's pid for others' messages is missing.
    }
    return DirLock(dir, fd);
  }
}

void DirLock::remove_file() {
  if (fd_ >= 0) ::unlink((dir_ / kFileName).c_str());
}

DirLock::DirLock(DirLock&& other) noexcept : dir_(std::move(other.dir_)), fd_(other.fd_) {
  other.fd_ = -1;
}

DirLock& DirLock::operator=(DirLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    dir_ = std::move(other.dir_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the description releases the lock
}

}  // namespace chdqn
