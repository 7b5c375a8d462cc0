// check_profile DIR/profile.csv MODE — the physics check of an example's output.
// Reads the c column of profile.csv (header z,c,P,tau,mu,I,gammadot,phi,F_seg,w,D,c_steady)
// and checks, with explicit tolerances:
//   top     the top cell holds the largest c and c_top > 10 c_bottom: large
//           grains enriched at the top;
//   bottom  the mirror: the bottom cell holds the largest c and c_bottom > 10 c_top;
//   walls   c at both walls exceeds c at the centre cell(s) by more than 1 %,
//           and the profile is symmetric: |c_i − c_{N−1−i}| ≤ 1e-9 max c.
// Also: every c finite and ≥ 0. Exit status 0 when all hold; the reason otherwise.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: check_profile profile.csv top|bottom|walls\n");
    return 2;
  }
  const std::string path = argv[1], mode = argv[2];
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "check_profile: cannot open %s\n", path.c_str());
    return 1;
  }
  std::string line;
  std::getline(in, line);
  if (line != "z,c,P,tau,mu,I,gammadot,phi,F_seg,w,D,c_steady") {
    std::fprintf(stderr, "check_profile: %s:1: unexpected header '%s'\n", path.c_str(), line.c_str());
    return 1;
  }
  std::vector<double> c;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream is(line);
    std::string z, cs;
    std::getline(is, z, ',');
    std::getline(is, cs, ',');
    char* end = nullptr;
    const double v = std::strtod(cs.c_str(), &end);
    if (cs.empty() || *end != '\0' || !std::isfinite(v) || v < 0) {
      std::fprintf(stderr, "check_profile: %s:%d: c = '%s' is not a finite value >= 0\n", path.c_str(), lineno,
                   cs.c_str());
      return 1;
    }
    c.push_back(v);
  }
  const std::size_t n = c.size();
  if (n < 3) {
    std::fprintf(stderr, "check_profile: %s: only %zu rows\n", path.c_str(), n);
    return 1;
  }
  const double cmax = *std::max_element(c.begin(), c.end());
  std::printf("check_profile %s: %zu cells, c_bottom = %.6g, c_centre = %.6g, c_top = %.6g\n", mode.c_str(), n,
              c.front(), c[n / 2], c.back());
  auto fail = [&](const std::string& why) {
    std::fprintf(stderr, "check_profile %s: FAILED: %s\n", mode.c_str(), why.c_str());
    return 1;
  };
  if (mode == "top" || mode == "bottom") {
    const bool up = mode == "top";
    if ((up ? c.back() : c.front()) < cmax) return fail("the largest c is not at the " + mode + " cell");
    const double a = up ? c.back() : c.front(), b = up ? c.front() : c.back();
    if (!(a > 10.0 * b)) return fail("enrichment ratio below 10");
  } else if (mode == "walls") {
    const double centre = n % 2 ? c[n / 2] : 0.5 * (c[n / 2 - 1] + c[n / 2]);
    if (!(c.front() > 1.01 * centre && c.back() > 1.01 * centre)) return fail("walls not enriched over the centre");
    for (std::size_t i = 0; i < n; ++i)
      if (std::abs(c[i] - c[n - 1 - i]) > 1e-9 * cmax) return fail("not symmetric at cell " + std::to_string(i));
  } else {
    return fail("unknown mode '" + mode + "'");
  }
  std::printf("check_profile %s: OK\n", mode.c_str());
  return 0;
}
