#include "vigil/core/output_file.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include <unistd.h>

namespace vigil {

namespace fs = std::filesystem;

OutputFile::OutputFile(std::string path)
    : path_(std::move(path)), uncaught_at_start_(std::uncaught_exceptions()) {
  const fs::path p(path_);
  // Hidden, and named for what it is, should a killed run leave it behind.
  temp_ = (p.parent_path() / fmt::format(".{}.part-{}", p.filename().string(), ::getpid())).string();
}

OutputFile::~OutputFile() {
  if (std::uncaught_exceptions() > uncaught_at_start_) {
    discard();
    return;
  }
  try {
    commit();
  } catch (const std::exception&) {
    discard();  // a destructor cannot report; the writer that owns us commits explicitly to hear of it
  }
}

void OutputFile::commit() {
  if (done_) return;
  done_ = true;
  std::error_code ec;
  fs::rename(temp_, path_, ec);
  if (ec) {
    discard();
    throw std::runtime_error(fmt::format("cannot move {} into place as {}: {}", temp_, path_, ec.message()));
  }
}

void OutputFile::discard() noexcept {
  done_ = true;
  std::error_code ec;
  fs::remove(temp_, ec);
}

void write_text_file(const std::string& path, std::string_view text) {
  OutputFile out(path);
  std::FILE* f = std::fopen(out.temp_path().c_str(), "wb");
  if (f == nullptr) throw std::runtime_error(fmt::format("cannot write {}: {}", path, std::strerror(errno)));
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int write_errno = errno;
  if (std::fclose(f) != 0 || !written) {
    out.discard();
    throw std::runtime_error(fmt::format("cannot write {}: {}", path, std::strerror(written ? errno : write_errno)));
  }
  out.commit();
}

void refuse_to_overwrite(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs) {
  for (const std::string& out : outputs) {
    if (out.empty()) continue;
    for (const std::string& in : inputs) {
      if (in.empty()) continue;
      std::error_code ec;
      if (fs::equivalent(out, in, ec) && !ec)
        throw std::invalid_argument(fmt::format("refusing to write {}: it is the input {}", out, in));
    }
  }
}

}  // namespace vigil
