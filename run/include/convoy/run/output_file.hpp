#pragma once
// A run output file (ticks.csv, summary.json, summary.txt, a ready file) written through a
// buffered stdio stream whose every failure keeps its cause: the file and the errno text, as
// in "cannot write /out/ticks.csv: No space left on device". Buffered data is checked where it
// reaches the OS (flush, close), not only at open: a full disk shows up there.
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace convoy::run {

class OutputFile {
 public:
  // Creates (or truncates) `path`. Throws std::runtime_error "cannot create PATH: <errno text>".
  explicit OutputFile(const std::filesystem::path& path);
  ~OutputFile();  // closes; a failure here is lost: Close() first to see it
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Appends. Never throws, no allocation. After the first failure nothing more is written and
  // ok() is false; the same holds for Flush and Close. Each returns ok().
  bool Write(std::string_view text) noexcept;
  bool Flush() noexcept;
  bool Close() noexcept;  // flushes and closes (later writes fail)

  bool ok() const { return errno_ == 0; }
  // Empty while ok(); else "cannot write PATH: <errno text>" (or "cannot close ...").
  std::string error() const;
  // Throws std::runtime_error(error()) unless ok().
  void ThrowIfFailed() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  void Fail(const char* what) noexcept;

  std::filesystem::path path_;
  std::unique_ptr<char[]> buffer_;
  std::FILE* file_ = nullptr;
  int errno_ = 0;
  const char* failed_at_ = "";  // "write", "close"
};

// Writes `text` as the whole content of `path` (create, write, close, each checked). Throws
// std::runtime_error with the cause (OutputFile::error()).
void WriteTextFile(const std::filesystem::path& path, std::string_view text);

}  // namespace convoy::run
