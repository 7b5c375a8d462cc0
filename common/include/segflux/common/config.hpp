#pragma once
// Strict reading of TOML input files (scenes, experiments, campaigns).
//
// Every value is read through a Section, which records the dotted key it read.
// Document::finish() then walks the whole file and rejects the first key nobody
// read: "an unused key is an error". Every error names the file, the line, the
// key and the offending value, e.g.
//   scene.toml:7: key 'plane_shear.P0' = -3: must be > 0
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace segflux::common {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Section {
 public:
  /// Numbers (integers are accepted where a double is expected). NaN and ±inf
  /// are always rejected. Without a default the key is required.
  double number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  double positive(const std::string& key) const;
  double positive(const std::string& key, double fallback) const;
  double non_negative(const std::string& key) const;
  double non_negative(const std::string& key, double fallback) const;
  long integer(const std::string& key) const;
  long integer(const std::string& key, long fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& fallback) const;
  /// A string that names a file (relative to the caller's base directory): not empty,
  /// no NUL. Every key naming a file is read through it.
  std::string filename(const std::string& key) const;
  /// A string that must be one of `allowed`; the error lists them.
  std::string choice(const std::string& key, const std::vector<std::string>& allowed) const;
  std::string choice(const std::string& key, const std::vector<std::string>& allowed,
                     const std::string& fallback) const;
  /// An array of exactly n numbers (n = 0: any length ≥ 1).
  std::vector<double> numbers(const std::string& key, std::size_t n = 0) const;
  std::vector<double> numbers(const std::string& key, std::size_t n, std::vector<double> fallback) const;

  bool has(const std::string& key) const;
  /// A sub-table; required unless optional_table is used.
  Section table(const std::string& key) const;
  std::optional<Section> optional_table(const std::string& key) const;

  /// Throw a ConfigError about `key` of this section (with its line) — for
  /// checks that involve several keys (e.g. "theta must be below 90°").
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  /// Mark a key as read without reading it (e.g. a comment-like `name`).
  void mark_used(const std::string& key) const;

  const std::string& file() const { return *file_; }
  std::string path(const std::string& key) const;  ///< dotted path of key
  const toml::table& raw() const { return *table_; }

 private:
  friend class Document;
  Section(const toml::table* t, std::string prefix, std::shared_ptr<const std::string> file,
          std::shared_ptr<std::set<std::string>> used);
  const toml::node* node(const std::string& key) const;  // marks used
  [[noreturn]] void fail_value(const std::string& key, const toml::node& n,
                               const std::string& what) const;

  const toml::table* table_;
  std::string prefix_;
  std::shared_ptr<const std::string> file_;
  std::shared_ptr<std::set<std::string>> used_;
};

class Document {
 public:
  /// Parse a file; a syntax error becomes ConfigError "file:line:col: message", a
  /// directory "path: is a directory".
  static Document load(const std::string& path);
  /// Parse text (tests, built-in defaults); `name` stands in for the file name.
  static Document parse(const std::string& text, const std::string& name);

  Section root() const;
  /// Reject the first key that was never read, naming it with its line.
  void finish() const;
  const toml::table& table() const { return *table_; }
  const std::string& file() const { return *file_; }

 private:
  std::shared_ptr<toml::table> table_;
  std::shared_ptr<const std::string> file_;
  std::shared_ptr<std::set<std::string>> used_;
};

/// Format a value the way it appeared in the file (for error messages).
std::string describe(const toml::node& n);

}  // namespace segflux::common
