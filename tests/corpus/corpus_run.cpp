// corpus_run — run one manifest of the bad-input corpus (tests/corpus/README.md).
//
//   corpus_run --segflux EXE --manifest FILE --data DIR --src DIR --work DIR [--only SUBSTR] [--show]
//
// For every [[case]] of the manifest: a fresh working directory WORK/<case> with the
// case's input files and the manifest's sentinel files (known content, at the names a
// successful run would write), then `EXE args...` in it (stdin /dev/null, stdout and
// stderr together, a time limit). A failing case is one where
//   - the command was killed by a signal, timed out, or exited 0 / >= 128 (a bad input
//     must fail with a status in 1..127; `rc = 0` cases must succeed instead),
//   - a message fragment (`expect`) is missing from its output, or one of `reject` is in it
//     (always rejected: "terminate called", "HDF5-DIAG", "std::bad_alloc", "unexpected
//     exception of an unknown type"),
//   - the output holds an invisible character (U+FEFF, U+200B, a control character),
//   - a file that existed before the run (inputs, sentinels) changed or vanished,
//   - a new regular file appeared (`allow_new` globs excepted; `rc = 0` cases: any),
//   - a file in `creates` is missing (rc = 0 cases).
// Cases marked `known = "issue15-..."` that fail are reported as "known failure,
// skipped" and do not fail the run; a marked case that passes is reported so the mark
// can be removed. Exit status: 0 when every unmarked case passed, 1 otherwise.
#include <fcntl.h>
#include <fnmatch.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace fs = std::filesystem;

namespace {

struct Paths {
  std::string segflux, data, src, work;
};

std::string subst(std::string s, const Paths& p, const fs::path& work) {
  const std::pair<const char*, std::string> keys[] = {
      {"{segflux}", p.segflux}, {"{data}", p.data}, {"{src}", p.src}, {"{work}", work.string()}};
  for (const auto& [k, v] : keys)
    for (std::size_t at = s.find(k); at != std::string::npos; at = s.find(k, at + v.size())) s.replace(at, std::strlen(k), v);
  return s;
}

std::string read_file(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + f.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file(const fs::path& f, const std::string& text) {
  if (f.has_parent_path()) fs::create_directories(f.parent_path());
  std::ofstream out(f, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + f.string());
}

std::vector<std::string> strings(const toml::node* n, const char* what) {
  std::vector<std::string> v;
  if (!n) return v;
  if (auto s = n->value<std::string>()) return {*s};
  const toml::array* a = n->as_array();
  if (!a) throw std::runtime_error(std::string(what) + ": expected a string or an array of strings");
  for (const auto& e : *a) {
    auto s = e.value<std::string>();
    if (!s) throw std::runtime_error(std::string(what) + ": expected strings");
    v.push_back(*s);
  }
  return v;
}

// One input file of a case: a string (its text) or a table (the placeholders {data},
// {src}, {work}, {segflux} are replaced in text and templates, not in copies)
//   { template = "name" | text = "..." | copy = "{data}/..." ,
//     replace = [["old", "new"], ...]   (each `old` must occur; every occurrence replaced)
//     drop_lines = ["substring", ...]   (lines containing it are removed; must match one)
//     prepend = "...", append = "...",
//     truncate = N  (keep the first N bytes; N < 0: drop the last -N),
//     xor = [[offset, byte], ...]  (offset < 0 counts from the end),
//     dir = true    (a directory instead of a file),
//     symlink = "target"  (a symbolic link instead of a file) }
std::string make_content(const std::string& case_name, const std::string& file, const toml::node& spec,
                         const toml::table& templates, const Paths& p, const fs::path& work) {
  if (auto s = spec.value<std::string>()) return subst(*s, p, work);
  const toml::table* t = spec.as_table();
  if (!t) throw std::runtime_error(case_name + ": files." + file + ": expected a string or a table");
  for (const auto& [k, v] : *t) {
    static const std::set<std::string> keys = {"template", "text",     "copy",     "replace", "drop_lines",
                                               "prepend",  "append",   "truncate", "xor",     "dir", "symlink"};
    if (!keys.count(std::string(k.str())))
      throw std::runtime_error(case_name + ": files." + file + ": unknown key '" + std::string(k.str()) + "'");
  }
  std::string c;
  if (auto tn = (*t)["template"].value<std::string>()) {
    auto tv = templates[*tn].value<std::string>();
    if (!tv) throw std::runtime_error(case_name + ": no template '" + *tn + "'");
    c = subst(*tv, p, work);
  } else if (auto tx = (*t)["text"].value<std::string>()) {
    c = subst(*tx, p, work);
  } else if (auto cp = (*t)["copy"].value<std::string>()) {
    c = read_file(subst(*cp, p, work));
  }
  if (const toml::array* r = (*t)["replace"].as_array()) {
    for (const auto& e : *r) {
      const toml::array* pair = e.as_array();
      if (!pair || pair->size() != 2) throw std::runtime_error(case_name + ": replace: expected [old, new] pairs");
      const std::string from = *(*pair)[0].value<std::string>(), to = *(*pair)[1].value<std::string>();
      std::size_t at = c.find(from);
      if (at == std::string::npos)
        throw std::runtime_error(case_name + ": files." + file + ": replace: '" + from + "' not found");
      for (; at != std::string::npos; at = c.find(from, at + to.size())) c.replace(at, from.size(), to);
    }
  }
  for (const std::string& d : strings(t->get("drop_lines"), "drop_lines")) {
    std::string outc, line;
    std::istringstream in(c);
    bool hit = false;
    while (std::getline(in, line))
      if (line.find(d) == std::string::npos) outc += line + "\n";
      else hit = true;
    if (!hit) throw std::runtime_error(case_name + ": files." + file + ": drop_lines: '" + d + "' not found");
    c = outc;
  }
  if (auto s = (*t)["prepend"].value<std::string>()) c = *s + c;
  if (auto s = (*t)["append"].value<std::string>()) c += *s;
  if (auto n = (*t)["truncate"].value<int64_t>()) {
    const int64_t keep = *n >= 0 ? *n : static_cast<int64_t>(c.size()) + *n;
    if (keep < 0 || keep > static_cast<int64_t>(c.size()))
      throw std::runtime_error(case_name + ": files." + file + ": truncate beyond the file's " +
                               std::to_string(c.size()) + " bytes");
    c.resize(static_cast<std::size_t>(keep));
  }
  if (const toml::array* x = (*t)["xor"].as_array()) {
    for (const auto& e : *x) {
      const toml::array* pair = e.as_array();
      if (!pair || pair->size() != 2) throw std::runtime_error(case_name + ": xor: expected [offset, byte] pairs");
      int64_t off = *(*pair)[0].value<int64_t>();
      const int64_t b = *(*pair)[1].value<int64_t>();
      if (off < 0) off += static_cast<int64_t>(c.size());
      if (off < 0 || off >= static_cast<int64_t>(c.size()))
        throw std::runtime_error(case_name + ": files." + file + ": xor offset outside the file");
      c[static_cast<std::size_t>(off)] = static_cast<char>(c[static_cast<std::size_t>(off)] ^ static_cast<char>(b));
    }
  }
  return c;
}

// Every regular file under `root` (relative path → content).
std::map<std::string, std::string> snapshot(const fs::path& root) {
  std::map<std::string, std::string> m;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, fs::directory_options::skip_permission_denied, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (it->is_symlink()) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file()) m[fs::relative(it->path(), root).string()] = read_file(it->path());
  }
  return m;
}

struct Result {
  bool signaled = false, timed_out = false;
  int code = 0;  // exit status or signal
  double seconds = 0;
  std::string output;
};

Result run(const std::vector<std::string>& argv, const fs::path& cwd, double timeout, long memory_mb) {
  const fs::path log = cwd / ".corpus-output";
  Result r;
  // SIGCHLD stays blocked in this process and is waited for with a timeout (no polling)
  sigset_t chld;
  sigemptyset(&chld);
  sigaddset(&chld, SIGCHLD);
  sigprocmask(SIG_BLOCK, &chld, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    sigprocmask(SIG_UNBLOCK, &chld, nullptr);
    ::setpgid(0, 0);
    if (memory_mb > 0) {  // address-space limit: a runaway allocation fails instead of filling the machine
      const rlim_t b = static_cast<rlim_t>(memory_mb) * 1024 * 1024;
      const struct rlimit rl = {b, b};
      ::setrlimit(RLIMIT_AS, &rl);
    }
    if (::chdir(cwd.c_str()) != 0) ::_exit(126);
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(out, 2);
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    ::execv(a[0], a.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  int status = 0;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    const double left = timeout - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (left <= 0) {
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      r.timed_out = true;
      break;
    }
    struct timespec ts;
    ts.tv_sec = static_cast<time_t>(left);
    ts.tv_nsec = static_cast<long>((left - static_cast<double>(ts.tv_sec)) * 1e9);
    ::sigtimedwait(&chld, nullptr, &ts);  // a SIGCHLD (any child) or the time limit
  }
  ::kill(-pid, SIGKILL);  // anything the command left running in its group
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (WIFSIGNALED(status)) {
    r.signaled = true;
    r.code = WTERMSIG(status);
  } else {
    r.code = WEXITSTATUS(status);
  }
  r.output = read_file(log);
  fs::remove(log);
  return r;
}

// The first invisible character of s, described, or "".
std::string invisible(const std::string& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(s[i]);
    if (ch < 0x20 && ch != '\n' && ch != '\t' && ch != '\r')
      return "control character 0x" + std::to_string(ch) + " at byte " + std::to_string(i);
    if (ch == 0xEF && s.compare(i, 3, "\xEF\xBB\xBF") == 0) return "U+FEFF (BOM) at byte " + std::to_string(i);
    if (ch == 0xE2 && s.compare(i, 3, "\xE2\x80\x8B") == 0) return "U+200B at byte " + std::to_string(i);
  }
  return "";
}

std::string quote(const std::string& a) {
  if (!a.empty() && a.find_first_of(" '\"\\$") == std::string::npos) return a;
  std::string q = "'";
  for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

bool matches_any(const std::string& rel, const std::vector<std::string>& globs) {
  for (const auto& g : globs)
    if (::fnmatch(g.c_str(), rel.c_str(), 0) == 0) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  Paths p;
  std::string manifest, only;
  bool show = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--segflux") p.segflux = fs::absolute(next()).string();
      else if (a == "--manifest") manifest = next();
      else if (a == "--data") p.data = fs::absolute(next()).string();
      else if (a == "--src") p.src = fs::absolute(next()).string();
      else if (a == "--work") p.work = fs::absolute(next()).string();
      else if (a == "--only") only = next();
      else if (a == "--show") show = true;
      else throw std::runtime_error("unknown option " + a);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "corpus_run: %s\n", e.what());
      return 2;
    }
  }
  if (p.segflux.empty() || manifest.empty() || p.work.empty()) {
    std::fprintf(stderr, "usage: corpus_run --segflux EXE --manifest FILE --data DIR --src DIR --work DIR [--only S] [--show]\n");
    return 2;
  }
  toml::table m;
  try {
    m = toml::parse_file(manifest);
  } catch (const toml::parse_error& e) {
    std::fprintf(stderr, "corpus_run: %s:%u: %s\n", manifest.c_str(), e.source().begin.line,
                 std::string(e.description()).c_str());
    return 2;
  }
  const std::string kind = m["kind"].value_or(std::string(fs::path(manifest).stem()));
  const toml::table templates = m["templates"].as_table() ? *m["templates"].as_table() : toml::table{};
  const toml::table defaults = m["defaults"].as_table() ? *m["defaults"].as_table() : toml::table{};
  const toml::array* cases = m["case"].as_array();
  if (!cases || cases->empty()) {
    std::fprintf(stderr, "corpus_run: %s: no [[case]]\n", manifest.c_str());
    return 2;
  }
  const double default_timeout = defaults["timeout"].value_or(10.0);
  const std::vector<std::string> default_sentinels = strings(defaults.get("sentinels"), "defaults.sentinels");
  const std::vector<std::string> default_allow = strings(defaults.get("allow_new"), "defaults.allow_new");
  const std::vector<std::string> default_prefix = strings(defaults.get("args_prefix"), "defaults.args_prefix");

  int n = 0, passed = 0;
  std::vector<std::string> failed, known_failed, known_passed;
  std::map<std::string, int> seen;
  const auto t_all = std::chrono::steady_clock::now();
  for (const auto& node : *cases) {
    const toml::table* c = node.as_table();
    const std::string name = c ? (*c)["name"].value_or(std::string()) : std::string();
    try {
      if (name.empty()) throw std::runtime_error("a [[case]] without a name");
      if (seen[name]++) throw std::runtime_error("duplicate case name " + name);
      for (const auto& [k, v] : *c) {  // a misspelt key would silently weaken the case
        static const std::set<std::string> known_keys = {"name",     "note",      "args",      "files",     "expect",
                                                         "reject",   "rc",        "creates",   "known",     "timeout",
                                                         "memory_mb", "sentinels", "allow_new", "no_prefix"};
        if (!known_keys.count(std::string(k.str()))) throw std::runtime_error("unknown key '" + std::string(k.str()) + "'");
      }
      if (c->contains("rc") && (*c)["rc"].value_or(int64_t{-1}) != 0)
        throw std::runtime_error("rc: only rc = 0 (must succeed) is supported; leave it out for a bad input");
      if (!only.empty() && name.find(only) == std::string::npos) continue;
      ++n;
      const fs::path work = fs::path(p.work) / kind / name;
      fs::remove_all(work);
      fs::create_directories(work);
      // inputs
      std::vector<std::string> inputs;
      if (const toml::table* files = (*c)["files"].as_table()) {
        for (const auto& [k, v] : *files) {
          const std::string f(k.str());
          inputs.push_back(f);
          if (const toml::table* t = v.as_table(); t && (*t)["dir"].value_or(false)) {
            fs::create_directories(work / f);
            continue;
          }
          if (const toml::table* t = v.as_table(); t && (*t)["symlink"].is_string()) {
            if ((work / f).has_parent_path()) fs::create_directories((work / f).parent_path());
            fs::create_symlink(subst(*(*t)["symlink"].value<std::string>(), p, work), work / f);
            continue;
          }
          write_file(work / f, make_content(name, f, v, templates, p, work));
        }
      }
      // sentinels: known content at the names a successful run would write
      const bool want_success = (*c)["rc"].value_or(int64_t{-1}) == 0;
      // a case that must succeed writes the outputs: no sentinels unless the case names some
      const std::vector<std::string> sentinels = c->contains("sentinels") ? strings(c->get("sentinels"), "sentinels")
                                                 : want_success           ? std::vector<std::string>{}
                                                                          : default_sentinels;
      for (const auto& s : sentinels) {
        bool is_input = false;
        for (const auto& f : inputs) is_input |= f == s;
        if (!is_input) write_file(work / s, "segflux corpus sentinel: " + s + " (must be left untouched)\n");
      }
      const std::string known = (*c)["known"].value_or(std::string());
      std::vector<std::string> expect = strings(c->get("expect"), "expect");
      if (expect.empty() && !want_success) throw std::runtime_error("no `expect` fragment");
      for (auto& e : expect) e = subst(e, p, work);
      // always rejected: traces of an exception or a library's diagnostics escaping to the user
      std::vector<std::string> reject = {"terminate called", "HDF5-DIAG", "unexpected exception of an unknown type",
                                         "std::bad_alloc"};
      for (const auto& e : strings(c->get("reject"), "reject")) reject.push_back(e);
      for (auto& e : reject) e = subst(e, p, work);
      std::vector<std::string> allow = default_allow;
      for (const auto& g : strings(c->get("allow_new"), "allow_new")) allow.push_back(g);
      const std::vector<std::string> creates = strings(c->get("creates"), "creates");
      std::vector<std::string> args{p.segflux};
      if (!(*c)["no_prefix"].value_or(false))
        for (const auto& a : default_prefix) args.push_back(subst(a, p, work));
      for (const auto& a : strings(c->get("args"), "args")) args.push_back(subst(a, p, work));
      const double timeout = (*c)["timeout"].value_or(default_timeout);
      const long memory_mb = (*c)["memory_mb"].value_or(defaults["memory_mb"].value_or(int64_t{0}));

      const auto before = snapshot(work);
      const Result r = run(args, work, timeout, memory_mb);
      const auto after = snapshot(work);

      std::vector<std::string> why;
      if (r.timed_out) why.push_back("timed out after " + std::to_string(timeout) + " s (killed)");
      else if (r.signaled) why.push_back("killed by signal " + std::to_string(r.code) + " (" + strsignal(r.code) + ")");
      else if (want_success && r.code != 0) why.push_back("exit status " + std::to_string(r.code) + ", expected 0");
      else if (!want_success && r.code == 0) why.push_back("exit status 0: the bad input was accepted");
      else if (!want_success && r.code >= 128) why.push_back("exit status " + std::to_string(r.code) + " >= 128");
      for (const auto& e : expect)
        if (r.output.find(e) == std::string::npos) why.push_back("message lacks the fragment: " + e);
      for (const auto& e : reject)
        if (r.output.find(e) != std::string::npos) why.push_back("message holds what it must not: " + e);
      if (const std::string inv = invisible(r.output); !inv.empty())
        why.push_back("the message holds an invisible character: " + inv);
      for (const auto& [f, content] : before) {
        auto it = after.find(f);
        if (it == after.end()) why.push_back("pre-existing file removed: " + f);
        else if (it->second != content) why.push_back("pre-existing file changed: " + f);
      }
      for (const auto& [f, content] : after)
        if (!before.count(f) && !want_success && !matches_any(f, allow))
          why.push_back("new file left behind by a failed run: " + f);
      for (const auto& f : creates)
        if (!after.count(f)) why.push_back("expected output missing: " + f);

      std::string cmd;
      for (std::size_t i = 0; i < args.size(); ++i) {
        if (i) cmd += ' ';
        cmd += quote(i ? args[i] : std::string("segflux"));
      }
      const std::string status = r.timed_out ? "timeout" : r.signaled ? "signal " + std::to_string(r.code)
                                                                      : "exit " + std::to_string(r.code);
      if (show)
        std::printf("---- %s (%s, %.2f s)\n$ %s\n%s", name.c_str(), status.c_str(), r.seconds, cmd.c_str(),
                    r.output.c_str());
      if (why.empty()) {
        if (known.empty()) {
          ++passed;
          std::printf("ok    %s (%s, %.2f s)\n", name.c_str(), status.c_str(), r.seconds);
        } else {
          known_passed.push_back(name + " [" + known + "]");
          std::printf("ok    %s (%s, %.2f s) -- marked known = \"%s\" but passes now: remove the mark\n", name.c_str(),
                      status.c_str(), r.seconds, known.c_str());
        }
      } else {
        std::string reasons;
        for (const auto& w : why) reasons += "\n        - " + w;
        std::string out = r.output.size() > 1500 ? r.output.substr(0, 1500) + "[...]\n" : r.output;
        if (known.empty()) {
          failed.push_back(name);
          std::printf("FAIL  %s (%s, %.2f s)%s\n      $ %s\n      output:\n%s\n", name.c_str(), status.c_str(),
                      r.seconds, reasons.c_str(), cmd.c_str(), out.c_str());
        } else {
          known_failed.push_back(name + " [" + known + "]");
          std::printf("known failure, skipped: %s [%s] (%s, %.2f s)%s\n      output: %s", name.c_str(), known.c_str(),
                      status.c_str(), r.seconds, reasons.c_str(), out.empty() ? "(none)\n" : out.c_str());
          if (!out.empty() && out.back() != '\n') std::printf("\n");
        }
      }
    } catch (const std::exception& e) {
      failed.push_back(name.empty() ? "(unnamed)" : name);
      std::printf("FAIL  %s: bad case in %s: %s\n", name.c_str(), manifest.c_str(), e.what());
    }
    std::fflush(stdout);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();
  std::printf("\ncorpus %s: %d cases, %d passed, %zu failed, %zu known failures skipped, %zu known marks passing "
              "(%.1f s)\n",
              kind.c_str(), n, passed, failed.size(), known_failed.size(), known_passed.size(), secs);
  for (const auto& f : known_failed) std::printf("  known failure, skipped: %s\n", f.c_str());
  for (const auto& f : known_passed) std::printf("  known mark now passing (remove it): %s\n", f.c_str());
  for (const auto& f : failed) std::printf("  FAILED: %s\n", f.c_str());
  return failed.empty() ? 0 : 1;
}
