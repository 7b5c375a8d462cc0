// Uses the installed segflux::common and segflux::dem (ctest install.consumer):
//   1. common: a TOML string read strictly through common::Section; the unused
//      key is an error naming the file:line and the key;
//   2. dem: an experiment parsed from a string (defaults filled in, a bad value
//      rejected naming the key);
//   3. dem: a tiny cell (build_cell), 200 steps of the engine under P0 with
//      OpenMP linked in; everything stays finite and the grains stay in the cell.
// Prints "segflux-install-consumer: N of N checks passed" only when all pass.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <variant>

#include <segflux/common/config.hpp>
#include <segflux/dem/build.hpp>
#include <segflux/dem/contact.hpp>
#include <segflux/dem/experiment.hpp>
#include <segflux/dem/system.hpp>

namespace {
int checks = 0, passed = 0;
void check(bool ok, const std::string& what) {
  ++checks;
  passed += ok;
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

int main() {
  using namespace segflux;

  // 1. common::Section
  {
    const auto doc = common::Document::parse("[grain]\nd = 1.5e-3\nratio = 4\ncolour = \"red\"\n", "inline.toml");
    const common::Section g = doc.root().table("grain");
    check(g.positive("d") == 1.5e-3 && g.positive("ratio") == 4.0, "common::Section reads grain.d and grain.ratio");
    std::string msg;
    try {
      doc.finish();
    } catch (const common::ConfigError& e) {
      msg = e.what();
    }
    check(contains(msg, "inline.toml:4") && contains(msg, "grain.colour"),
          "common::Document::finish rejects the unused key: " + msg);
  }

  // 2. dem::parse_experiment
  {
    const dem::ExperimentConfig c = dem::parse_experiment(
        "experiment = \"rheology\"\nseed = 3\n[cell]\nP0 = 1000\nV = 1.5\nparticles = 60\nwidth_d = 10\n", "exp.toml");
    check(std::holds_alternative<dem::RheologyConfig>(c.kind) && c.seed == 3 && c.load.P0 == 1000 && c.load.V == 1.5 &&
              c.cell.particles == 60 && c.contact.kn == 8.1e5,
          "dem::parse_experiment fills the keys given and the paper's defaults");
    std::string msg;
    try {
      (void)dem::parse_experiment("experiment = \"rheology\"\n[cell]\nP0 = -1\n", "bad.toml");
    } catch (const std::exception& e) {
      msg = e.what();
    }
    check(contains(msg, "bad.toml") && contains(msg, "P0"), "dem::parse_experiment rejects P0 = -1: " + msg);
  }

  // 3. the engine on a tiny cell
  {
    dem::CellSpec spec;
    spec.particles = 40;
    spec.width_d = 8;
    std::mt19937_64 rng(7);
    dem::Particles p = dem::build_cell(spec, rng);
    dem::SystemParams sp;
    sp.Lx = spec.width_d * spec.d;
    sp.gz = -9.81;
    sp.P0 = 1600;
    sp.dt = 0.02 * dem::collision_time(sp.contact, dem::lightest_pair_meff(spec));
    sp.skin = 0.3 * spec.d;
    sp.max_overlap = 0.3;
    sp.plate_vmax = 0.25;
    dem::System sys(sp, std::move(p), 1);
    sys.run(200);
    bool finite = true, inside = true;
    const dem::Particles& q = sys.particles();
    for (std::size_t i = 0; i < q.size(); ++i) {
      finite = finite && std::isfinite(q.x[i]) && std::isfinite(q.z[i]) && std::isfinite(q.vz[i]);
      if (q.kind[i] == dem::Kind::bulk)
        inside = inside && q.z[i] > sys.bottom_surface() - spec.d && q.z[i] < sys.top_surface() + spec.d;
    }
    check(sys.steps() == 200 && finite && inside && sys.gap() > 0,
          "dem::System: 200 steps of a " + std::to_string(q.size()) + "-disk cell, gap " +
              std::to_string(sys.gap() / spec.d) + " d, checksum " + dem::state_checksum(sys));
  }

  std::printf("segflux-install-consumer: %d of %d checks passed\n", passed, checks);
  return passed == checks ? 0 : 1;
}
