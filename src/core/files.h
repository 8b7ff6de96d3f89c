// File helpers for run folders that are never half-valid: atomic whole-file writes
// (write to a temporary, fsync, rename, fsync the directory) and append-only CSV files whose
// rows are flushed as they are written and which can be truncated back to a checkpoint.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace chdqn {

// Replaces `path` with `content` atomically. Throws std::runtime_error naming the path; on
// failure the temporary is removed and `path` is untouched.
void atomic_write(const std::filesystem::path& path, const std::string& content);

// Creates (or replaces) `path` with `content` and fsyncs it; on failure removes `path` and
// throws std::runtime_error naming it. The building block of atomic writes.
void write_file_synced(const std::filesystem::path& path, const std::string& content);

// fsync()s a file or directory that already exists (throws on failure).
void fsync_path(const std::filesystem::path& path);

// Renames `from` to `to` and fsyncs the directory.
void atomic_rename(const std::filesystem::path& from, const std::filesystem::path& to);

std::string read_file(const std::filesystem::path& path);

class CsvFile {
 public:
  // Opens `path` for appending; writes `header` first if the file is new or empty. With
  // `truncate_to` >= 0 the file is first cut back to that many bytes (resume from checkpoint).
  CsvFile(const std::filesystem::path& path, const std::string& header, int64_t truncate_to = -1);
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  CsvFile(CsvFile&& other) noexcept;
  CsvFile& operator=(CsvFile&& other) noexcept;

  void row(const std::string& line);  // appends line + '\n' and flushes
  int64_t bytes() const;              // current size (a checkpoint records it)
  void sync();                        // fsync

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
};

}  // namespace chdqn
