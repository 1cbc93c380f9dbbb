#include "convoy/run/output_file.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace convoy::run {

namespace {

constexpr std::size_t kBufferBytes = 64 * 1024;

}  // namespace

OutputFile::OutputFile(const std::filesystem::path& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create " + path.string() + ": " + std::strerror(errno));
  }
  buffer_ = std::make_unique<char[]>(kBufferBytes);
  std::setvbuf(file_, buffer_.get(), _IOFBF, kBufferBytes);
}

OutputFile::~OutputFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void OutputFile::Fail(const char* what) noexcept {
  if (errno_ != 0) return;  // the first cause is the one to report
  errno_ = errno != 0 ? errno : EIO;
  failed_at_ = what;
}

bool OutputFile::Write(std::string_view text) noexcept {
  if (!ok()) return false;
  if (file_ == nullptr) {
    errno_ = EBADF;
    failed_at_ = "write";
    return false;
  }
  errno = 0;
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) Fail("write");
  return ok();
}

bool OutputFile::Flush() noexcept {
  if (!ok() || file_ == nullptr) return ok();
  errno = 0;
  if (std::fflush(file_) != 0) Fail("write");
  return ok();
}

bool OutputFile::Close() noexcept {
  if (file_ == nullptr) return ok();
  Flush();
  std::FILE* file = file_;
  file_ = nullptr;
  errno = 0;
  if (std::fclose(file) != 0) Fail("close");
  return ok();
}

std::string OutputFile::error() const {
  if (ok()) return {};
  return std::string("cannot ") + failed_at_ + " " + path_.string() + ": " + std::strerror(errno_);
}

void OutputFile::ThrowIfFailed() const {
  if (!ok()) throw std::runtime_error(error());
}

void WriteTextFile(const std::filesystem::path& path, std::string_view text) {
  OutputFile file(path);
  file.Write(text);
  file.Close();
  file.ThrowIfFailed();
}

}  // namespace convoy::run
