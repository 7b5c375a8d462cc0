#include "segflux/common/config.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "segflux/common/format.hpp"

namespace segflux::common {

namespace {
std::string line_of(const toml::node& n) {
  const auto& s = n.source();
  return s.begin.line ? ":" + std::to_string(s.begin.line) : "";
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
  return out;
}
}  // namespace

std::string describe(const toml::node& n) {
  std::ostringstream os;
  if (n.is_string())
    os << '"' << visible(n.as_string()->get()) << '"';
  else if (n.is_table())
    os << "(table)";
  else if (n.is_array())
    os << *n.as_array();
  else if (n.is_floating_point())
    os << toml_float(n.as_floating_point()->get());
  else
    n.visit([&](const auto& v) { os << v; });
  return os.str();
}

Section::Section(const toml::table* t, std::string prefix, std::shared_ptr<const std::string> file,
                 std::shared_ptr<std::set<std::string>> used)
    : table_(t), prefix_(std::move(prefix)), file_(std::move(file)), used_(std::move(used)) {}

std::string Section::path(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void Section::mark_used(const std::string& key) const { used_->insert(path(key)); }

const toml::node* Section::node(const std::string& key) const {
  const toml::node* n = table_->get(key);
  if (n) mark_used(key);
  return n;
}

bool Section::has(const std::string& key) const { return table_->contains(key); }

void Section::fail(const std::string& key, const std::string& what) const {
  const toml::node* n = table_->get(key);
  const std::string where = n ? line_of(*n) : line_of(*table_);
  throw ConfigError(*file_ + where + ": key '" + path(key) + "'" +
                    (n ? " = " + describe(*n) : "") + ": " + what);
}

void Section::fail_value(const std::string& key, const toml::node& n, const std::string& what) const {
  throw ConfigError(*file_ + line_of(n) + ": key '" + path(key) + "' = " + describe(n) + ": " + what);
}

double Section::number(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) {
    const std::string where = line_of(*table_);
    throw ConfigError(*file_ + where + ": missing required key '" + path(key) + "'");
  }
  double v;
  if (auto i = n->value_exact<int64_t>())
    v = static_cast<double>(*i);
  else if (auto d = n->value_exact<double>())
    v = *d;
  else
    fail_value(key, *n, "must be a number");
  if (!std::isfinite(v)) fail_value(key, *n, "must be finite");
  return v;
}

double Section::number(const std::string& key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

double Section::positive(const std::string& key) const {
  const double v = number(key);
  if (!(v > 0)) fail(key, "must be > 0");
  return v;
}
double Section::positive(const std::string& key, double fallback) const {
  return has(key) ? positive(key) : fallback;
}
double Section::non_negative(const std::string& key) const {
  const double v = number(key);
  if (!(v >= 0)) fail(key, "must be >= 0");
  return v;
}
double Section::non_negative(const std::string& key, double fallback) const {
  return has(key) ? non_negative(key) : fallback;
}

long Section::integer(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) throw ConfigError(*file_ + line_of(*table_) + ": missing required key '" + path(key) + "'");
  auto i = n->value_exact<int64_t>();
  if (!i) fail_value(key, *n, "must be an integer");
  return static_cast<long>(*i);
}
long Section::integer(const std::string& key, long fallback) const {
  return has(key) ? integer(key) : fallback;
}

bool Section::boolean(const std::string& key, bool fallback) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto b = n->value_exact<bool>();
  if (!b) fail_value(key, *n, "must be true or false");
  return *b;
}

std::string Section::string(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) throw ConfigError(*file_ + line_of(*table_) + ": missing required key '" + path(key) + "'");
  auto s = n->value_exact<std::string>();
  if (!s) fail_value(key, *n, "must be a string");
  return *s;
}
std::string Section::string(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

std::string Section::filename(const std::string& key) const {
  const std::string s = string(key);
  if (s.empty()) {
    std::string why = "must name a file (an empty string would resolve to the directory of ";
    why += *file_;
    fail(key, why + ")");
  }
  if (s.find('\0') != std::string::npos) fail(key, "a file name cannot contain a NUL character");
  return s;
}

std::string Section::choice(const std::string& key, const std::vector<std::string>& allowed) const {
  const std::string s = string(key);
  for (const auto& a : allowed)
    if (a == s) return s;
  fail(key, "must be one of: " + join(allowed));
}
std::string Section::choice(const std::string& key, const std::vector<std::string>& allowed,
                            const std::string& fallback) const {
  return has(key) ? choice(key, allowed) : fallback;
}

std::vector<double> Section::numbers(const std::string& key, std::size_t n) const {
  const toml::node* nd = node(key);
  if (!nd) throw ConfigError(*file_ + line_of(*table_) + ": missing required key '" + path(key) + "'");
  const toml::array* a = nd->as_array();
  if (!a) fail_value(key, *nd, "must be an array of numbers");
  if ((n && a->size() != n) || a->empty())
    fail_value(key, *nd, n ? "must have exactly " + std::to_string(n) + " numbers" : "must not be empty");
  std::vector<double> out;
  for (const auto& e : *a) {
    double v;
    if (auto i = e.value_exact<int64_t>())
      v = static_cast<double>(*i);
    else if (auto d = e.value_exact<double>())
      v = *d;
    else
      fail_value(key, *nd, "must be an array of numbers");
    if (!std::isfinite(v)) fail_value(key, *nd, "must contain finite numbers");
    out.push_back(v);
  }
  return out;
}
std::vector<double> Section::numbers(const std::string& key, std::size_t n,
                                     std::vector<double> fallback) const {
  return has(key) ? numbers(key, n) : fallback;
}

Section Section::table(const std::string& key) const {
  auto t = optional_table(key);
  if (!t) throw ConfigError(*file_ + ": missing required table [" + path(key) + "]");
  return *t;
}

std::optional<Section> Section::optional_table(const std::string& key) const {
  const toml::node* n = table_->get(key);
  if (!n) return std::nullopt;
  if (!n->is_table()) fail_value(key, *n, "must be a table");
  mark_used(key);
  return Section(n->as_table(), path(key), file_, used_);
}

Document Document::load(const std::string& path) {
  // toml++ reads a directory as an empty file ("missing required key ..." follows).
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(visible_path(path) + ": is a directory (a TOML file is expected)");
  try {
    Document d;
    d.table_ = std::make_shared<toml::table>(toml::parse_file(path));
    d.file_ = std::make_shared<const std::string>(path);
    d.used_ = std::make_shared<std::set<std::string>>();
    return d;
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(path + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                      std::string(e.description()));
  }
}

Document Document::parse(const std::string& text, const std::string& name) {
  try {
    Document d;
    d.table_ = std::make_shared<toml::table>(toml::parse(text, name));
    d.file_ = std::make_shared<const std::string>(name);
    d.used_ = std::make_shared<std::set<std::string>>();
    return d;
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(name + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                      std::string(e.description()));
  }
}

Section Document::root() const { return Section(table_.get(), "", file_, used_); }

void Document::finish() const {
  // Depth-first: the first key (in file order within a table) that was never read.
  auto walk = [&](auto&& self, const toml::table& t, const std::string& prefix) -> void {
    for (const auto& [k, v] : t) {
      const std::string p = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (!used_->count(p))
        throw ConfigError(*file_ + line_of(v) + ": unknown key '" + p + "' = " + describe(v) +
                          " (not used by this " +
                          (prefix.empty() ? std::string("file") : "table [" + prefix + "]") + ")");
      if (const toml::table* sub = v.as_table()) self(self, *sub, p);
    }
  };
  walk(walk, *table_, "");
}

}  // namespace segflux::common
