// make_law_file OUT.h5 [WITHOUT...] — write the built-in law set to a law file,
// leaving out the named tables (F, G, drag, diffusivity). The CLI tests use it
// to make "a law file that has no G table" with laws::write_law_file.
#include <cstdio>
#include <exception>
#include <string>

#include "segflux/laws/law_set.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: make_law_file OUT.h5 [F|G|drag|diffusivity ...]\n");
    return 2;
  }
  try {
    segflux::laws::LawSet l = segflux::laws::paper_law_set();
    std::string dropped;
    for (int i = 2; i < argc; ++i) {
      const std::string t = argv[i];
      if (t == "F") l.F.reset();
      else if (t == "G") l.G.reset();
      else if (t == "drag") l.drag.reset();
      else if (t == "diffusivity") l.diffusivity.reset();
      else throw std::invalid_argument("unknown table '" + t + "'");
      dropped += " " + t;
    }
    l.provenance.source = "test law file: built-in law set without" + dropped;
    l.provenance.command = "tests/cli/make_law_file";
    segflux::laws::write_law_file(argv[1], l);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_law_file: %s\n", e.what());
    return 1;
  }
  return 0;
}
