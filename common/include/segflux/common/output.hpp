#pragma once
// Outputs that never look valid when they are not: every file is written under
// a temporary name in its final directory and renamed into place only when the
// whole set is complete (OutputSet::commit). A run that fails before commit
// leaves only the temporary names, which the destructor removes.
#include <filesystem>
#include <string>
#include <vector>

namespace segflux::common {

class OutputSet {
 public:
  /// Creates `dir` if needed. Throws std::runtime_error naming the directory.
  explicit OutputSet(std::filesystem::path dir);
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  /// The temporary path to write `name` to (e.g. "profile.csv" →
  /// "dir/.profile.csv.tmp-<pid>"); registered for commit.
  std::filesystem::path temp_path(const std::string& name);
  /// The final path of `name`.
  std::filesystem::path final_path(const std::string& name) const { return dir_ / name; }
  /// Rename every registered file into place.
  void commit();
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> files_;  // temp → final
  bool committed_ = false;
};

/// Write `text` to `path` atomically (temporary name + rename).
void write_text_atomic(const std::filesystem::path& path, const std::string& text);

/// Current UTC time, ISO 8601 ("2026-12-12T17:05:00Z").
std::string utc_now_iso8601();

}  // namespace segflux::common
