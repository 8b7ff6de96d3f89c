// DirLock: an exclusive OS lock on a folder, held for the whole life of the writer that owns
// it (a training process on its run folder). A second writer is refused instead of
// interleaving rows into the same files; the kernel releases the lock when the holder exits in
// any way, SIGKILL included, so a stale lock never needs cleaning up.
//
// The lock is an open-file-description lock (fcntl F_OFD_SETLK) on `<dir>/.lock`, a file that
// holds the holder's pid (for the message of the refused writer). fcntl locks are the kind NFS
// carries to the server (NLM / NFSv4 locking), so they also exclude writers on other machines
// of a cluster that share the folder (docs/slurm.md).
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>

namespace chdqn {

class DirLock {
 public:
  static constexpr const char* kFileName = ".lock";

  // Creates `dir` (and its parents) if needed and takes the lock. On refusal returns nullopt
  // and sets `holder` to a description of who holds it ("pid 1234" or "another process").
  // Throws std::runtime_error if the folder or lock file cannot be created. The lock is taken
  // on the file that is at the path once it is held (one unlinked meanwhile does not count).
  static std::optional<DirLock> try_acquire(const std::filesystem::path& dir, std::string* holder);

  DirLock(DirLock&& other) noexcept;
  DirLock& operator=(DirLock&& other) noexcept;
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;
  ~DirLock();

  const std::filesystem::path& dir() const { return dir_; }

  // Removes the lock file while the lock is still held (for a folder its writer made and leaves
  // again empty); the lock ends when the object goes away. A writer that opened the file before
  // is refused meanwhile, and one that locks it after that finds it unlinked and starts over.
  void remove_file();

 private:
  DirLock(std::filesystem::path dir, int fd) : dir_(std::move(dir)), fd_(fd) {}
  std::filesystem::path dir_;
  int fd_ = -1;
};

}  // namespace chdqn
