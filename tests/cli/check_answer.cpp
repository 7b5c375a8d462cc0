// check_answer ANSWER.toml [PREFIX=]FILE... — compare a run's key numbers with
// its committed answer file (the SUNDIALS examples' .out files, as TOML).
//
// The run's values come from its output files, each key a dotted path:
//   *.toml  every value by its path (summary.toml: c_top, steady.regions, ...);
//   *.csv   a header row of column names, then rows of numbers: row<k>.<column>
//           (k from 0), and centre_of_mass = Σ z c / Σ c when there are columns
//           z and c (uniform cells: the centre of mass of the profile);
// with PREFIX= every key of that file is PREFIX.<key>.
//
// The answer file is flat TOML: `dotted.key = value` lines (comments kept), then
// an optional [tolerance] table of per-key allowances, e.g.
//   "transient.steps" = { rel = 0.1 }     # within 10 %
//   "steady.mass_drift" = { abs = 1e-12 } # ~0: an absolute floor
// Default allowances: a float to 4 significant digits, |a − b| ≤ 5e-4 max(|a|, |b|);
// an integer, string, boolean or array exactly. A given rel or abs replaces the
// default: |a − b| ≤ max(rel max(|a|, |b|), abs).
//
// Each key that differs is printed as
//   examples/scenes/chute.answer.toml: steady.c_top = 1.234e-05, answer 1.240e-05 (4 significant digits)
// and the exit status is 1. With SEGFLUX_REGENERATE=1 in the environment (or
// --regenerate first) the values of the answer file are rewritten from the run
// instead (floats to 4 significant digits; keys, comments, order and the
// [tolerance] table kept), so that its diff shows what changed.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace {

namespace fs = std::filesystem;

constexpr double kSignificant4 = 5e-4;

struct Value {
  enum Kind { floating, integer, text } kind = text;
  double x = 0;        // floating and integer
  std::string repr;    // how it is written in an answer file
};

std::string format_float(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3e", x);
  return buf;
}

Value value_of(const toml::node& n) {
  Value v;
  if (const auto* f = n.as_floating_point()) {
    v.kind = Value::floating;
    v.x = f->get();
    v.repr = format_float(v.x);
  } else if (const auto* i = n.as_integer()) {
    v.kind = Value::integer;
    v.x = static_cast<double>(i->get());
    v.repr = std::to_string(i->get());
  } else {
    std::ostringstream os;
    n.visit([&](const auto& x) { os << toml::toml_formatter{x}; });
    v.repr = os.str();
  }
  return v;
}

using Values = std::map<std::string, Value>;

void flatten(const toml::table& t, const std::string& prefix, Values& out) {
  for (const auto& [k, n] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = n.as_table()) flatten(*sub, key, out);
    else out[key] = value_of(n);
  }
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, sep)) out.push_back(cell);
  return out;
}

double parse_number(const std::string& s, const std::string& where) {
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0') throw std::runtime_error(where + ": '" + s + "' is not a number");
  return x;
}

void read_csv(const fs::path& path, const std::string& prefix, Values& out) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> columns = split(line, ',');
  std::vector<std::vector<double>> rows;
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    const std::vector<std::string> cells = split(line, ',');
    if (cells.size() != columns.size())
      throw std::runtime_error(path.string() + ":" + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                               " fields, the header has " + std::to_string(columns.size()));
    std::vector<double> row;
    for (const auto& c : cells) row.push_back(parse_number(c, path.string() + ":" + std::to_string(lineno)));
    rows.push_back(row);
  }
  const std::string p = prefix.empty() ? "" : prefix + ".";
  int z = -1, c = -1;
  for (std::size_t j = 0; j < columns.size(); ++j) {
    if (columns[j] == "z") z = static_cast<int>(j);
    if (columns[j] == "c") c = static_cast<int>(j);
    for (std::size_t k = 0; k < rows.size(); ++k)
      out[p + "row" + std::to_string(k) + "." + columns[j]] = {Value::floating, rows[k][j], format_float(rows[k][j])};
  }
  if (z >= 0 && c >= 0) {
    double zc = 0, m = 0;
    for (const auto& r : rows) {
      zc += r[z] * r[c];
      m += r[c];
    }
    out[p + "centre_of_mass"] = {Value::floating, zc / m, format_float(zc / m)};
  }
}

Values read_run(const std::vector<std::string>& inputs) {
  Values out;
  for (const auto& spec : inputs) {
    const auto eq = spec.find('=');
    const std::string prefix = eq == std::string::npos ? "" : spec.substr(0, eq);
    const fs::path path = eq == std::string::npos ? spec : spec.substr(eq + 1);
    if (path.extension() == ".csv") {
      read_csv(path, prefix, out);
    } else {
      toml::table t;
      try {
        t = toml::parse_file(path.string());
      } catch (const toml::parse_error& e) {
        throw std::runtime_error(path.string() + ": " + std::string(e.description()));
      }
      flatten(t, prefix, out);
    }
  }
  return out;
}

struct Tolerance {
  double rel = -1, abs = -1;  // < 0: not given
};

std::string describe(const Value& answer, const Tolerance& t) {
  std::string s;
  char buf[64];
  if (t.rel >= 0) {
    std::snprintf(buf, sizeof buf, "within %g %%", 100 * t.rel);
    s = buf;
  }
  if (t.abs >= 0) {
    std::snprintf(buf, sizeof buf, "%g absolute", t.abs);
    s += (s.empty() ? "" : " or ") + std::string(buf);
  }
  if (!s.empty()) return s;
  return answer.kind == Value::floating ? "4 significant digits" : "exact";
}

bool agrees(const Value& run, const Value& answer, const Tolerance& t) {
  if (answer.kind == Value::text || run.kind == Value::text) return run.repr == answer.repr;
  if (std::isnan(answer.x) || std::isnan(run.x)) return std::isnan(answer.x) && std::isnan(run.x);
  const double scale = std::max(std::fabs(run.x), std::fabs(answer.x));
  const bool given = t.rel >= 0 || t.abs >= 0;
  const double rel = given ? std::max(t.rel, 0.0) : (answer.kind == Value::floating ? kSignificant4 : 0.0);
  return std::fabs(run.x - answer.x) <= std::max(rel * scale, std::max(t.abs, 0.0));
}

std::string shown(const fs::path& p) {
  const fs::path rel = fs::absolute(p).lexically_normal().lexically_relative(SEGFLUX_SOURCE_DIR);
  return rel.empty() || *rel.begin() == ".." ? p.string() : rel.string();
}

const std::regex kAnswerLine(R"(^(\s*)([A-Za-z0-9_.-]+)(\s*=\s*)(.*)$)");

// Rewrite the values of the `key = value` lines above the first [table] header.
void regenerate(const fs::path& path, const Values& run) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::ostringstream out;
  std::string line;
  bool in_table = false;
  int keys = 0;
  while (std::getline(in, line)) {
    std::smatch m;
    in_table = in_table || (!line.empty() && line[0] == '[');
    if (!in_table && std::regex_match(line, m, kAnswerLine)) {
      const auto it = run.find(m[2]);
      if (it == run.end()) throw std::runtime_error(shown(path) + ": " + std::string(m[2]) + " is not in the run's output");
      line = std::string(m[1]) + std::string(m[2]) + std::string(m[3]) + it->second.repr;
      ++keys;
    }
    out << line << '\n';
  }
  in.close();
  std::ofstream(path, std::ios::trunc) << out.str();
  std::printf("check_answer: regenerated %d keys of %s\n", keys, shown(path).c_str());
}

int check(const fs::path& path, const Values& run) {
  const toml::table t = toml::parse_file(path.string());
  std::map<std::string, Tolerance> tol;
  if (const auto* tt = t["tolerance"].as_table())
    for (const auto& [k, n] : *tt) {
      const auto* e = n.as_table();
      if (!e) throw std::runtime_error(shown(path) + ": [tolerance] " + std::string(k.str()) + " is not { rel = , abs = }");
      tol[std::string(k.str())] = {(*e)["rel"].value_or(-1.0), (*e)["abs"].value_or(-1.0)};
    }
  toml::table answers = t;
  answers.erase("tolerance");
  Values expected;
  flatten(answers, "", expected);
  int bad = 0;
  for (const auto& [key, answer] : expected) {
    const auto it = run.find(key);
    if (it == run.end()) {
      std::printf("%s: %s is not in the run's output, answer %s\n", shown(path).c_str(), key.c_str(),
                  answer.repr.c_str());
      ++bad;
      continue;
    }
    const auto ti = tol.find(key);
    const Tolerance tk = ti == tol.end() ? Tolerance{} : ti->second;
    if (!agrees(it->second, answer, tk)) {
      std::printf("%s: %s = %s, answer %s (%s)\n", shown(path).c_str(), key.c_str(), it->second.repr.c_str(),
                  answer.repr.c_str(), describe(answer, tk).c_str());
      ++bad;
    }
  }
  for (const auto& entry : tol)
    if (!expected.count(entry.first))
      throw std::runtime_error(shown(path) + ": [tolerance] for " + entry.first + ", which has no answer");
  if (bad) {
    std::printf("ANSWER CHECK FAILED: %d of %zu keys differ from %s. If the change is intended, regenerate the "
                "answers (cmake --build BUILD --target regenerate_answers) and commit the diff.\n",
                bad, expected.size(), shown(path).c_str());
    return 1;
  }
  std::printf("check_answer: %zu keys agree with %s\n", expected.size(), shown(path).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  const char* env = std::getenv("SEGFLUX_REGENERATE");
  bool regen = env && std::string(env) == "1";
  if (!args.empty() && args.front() == "--regenerate") {
    regen = true;
    args.erase(args.begin());
  }
  if (args.size() < 2) {
    std::fprintf(stderr, "usage: check_answer [--regenerate] ANSWER.toml [PREFIX=]FILE.toml|FILE.csv...\n");
    return 2;
  }
  try {
    const fs::path answer = args.front();
    const Values run = read_run({args.begin() + 1, args.end()});
    if (regen) {
      regenerate(answer, run);
      return 0;
    }
    return check(answer, run);
  } catch (const std::exception& e) {
    std::printf("ANSWER CHECK FAILED: %s\n", e.what());
    return 1;
  }
}
