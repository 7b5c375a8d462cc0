#include "segflux/common/output.hpp"

#include <chrono>
#include <ctime>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include <unistd.h>

namespace segflux::common {

namespace fs = std::filesystem;

OutputSet::OutputSet(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_))
    throw std::runtime_error("cannot create output directory '" + dir_.string() + "': " + ec.message());
}

OutputSet::~OutputSet() {
  if (committed_) return;
  std::error_code ec;
  for (const auto& [tmp, fin] : files_) fs::remove(tmp, ec);
}

fs::path OutputSet::temp_path(const std::string& name) {
  fs::path tmp = dir_ / ("." + name + ".tmp-" + std::to_string(::getpid()));
  files_.emplace_back(tmp, dir_ / name);
  return tmp;
}

void OutputSet::commit() {
  for (const auto& [tmp, fin] : files_) {
    std::error_code ec;
    fs::rename(tmp, fin, ec);
    if (ec) throw std::runtime_error("cannot rename '" + tmp.string() + "' to '" + fin.string() + "': " + ec.message());
  }
  committed_ = true;
}

void write_text_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.parent_path() / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write '" + tmp.string() + "'");
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("error writing '" + tmp.string() + "'");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot rename into '" + path.string() + "'");
  }
}

std::string utc_now_iso8601() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace segflux::common
