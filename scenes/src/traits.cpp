// Each scene type's reader and echo (traits.hpp), then the functions that pick
// the type by name over SceneParams.
#include "segflux/scenes/traits.hpp"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>
#include <variant>

#include "segflux/common/format.hpp"
#include "segflux/scenes/bounds.hpp"
#include "segflux/scenes/profile_csv.hpp"

namespace segflux::scenes {

namespace fs = std::filesystem;

namespace {
// |v| <= bound (bounds.hpp, which says why), else an error naming the key and value.
double within(const common::Section& t, const std::string& key, double v, double bound, const char* what) {
  if (std::abs(v) > bound)
    t.fail(key, std::string("|value| > ") + common::num(bound) + ": no dense granular flow has such " + what +
                    " (bound in scenes/bounds.hpp)");
  return v;
}
}  // namespace

PlaneShear SceneTraits<PlaneShear>::read(const common::Section& t, const fs::path&) {
  PlaneShear p;
  p.h = within(t, "h", t.positive("h"), bounds::length, "a thickness");
  p.P0 = within(t, "P0", t.positive("P0"), bounds::stress, "a pressure");
  p.V = within(t, "V", t.positive("V"), bounds::velocity, "a velocity");
  const auto g = t.numbers("g", 2);
  within(t, "g", std::hypot(g[0], g[1]), bounds::gravity, "a gravity");
  p.gx = g[0];
  p.gz = g[1];
  return p;
}

toml::table SceneTraits<PlaneShear>::echo(const PlaneShear& p) {
  return toml::table{{"h", p.h}, {"P0", p.P0}, {"V", p.V}, {"g", toml::array{p.gx, p.gz}}};
}

Chute SceneTraits<Chute>::read(const common::Section& t, const fs::path&) {
  Chute p;
  p.h = within(t, "h", t.positive("h"), bounds::length, "a thickness");
  p.theta_deg = t.positive("theta_deg");
  if (!(p.theta_deg < 90.0)) t.fail("theta_deg", "must be below 90");
  p.g = within(t, "g", t.positive("g", 9.81), bounds::gravity, "a gravity");
  return p;
}

toml::table SceneTraits<Chute>::echo(const Chute& p) {
  return toml::table{{"h", p.h}, {"theta_deg", p.theta_deg}, {"g", p.g}};
}

VerticalChute SceneTraits<VerticalChute>::read(const common::Section& t, const fs::path&) {
  VerticalChute p;
  p.W = within(t, "W", t.positive("W"), bounds::length, "a width");
  p.P_wall = within(t, "P_wall", t.positive("P_wall"), bounds::stress, "a pressure");
  p.g = within(t, "g", t.number("g", 9.81), bounds::gravity, "a gravity");
  if (p.g == 0.0) t.fail("g", "must be non-zero (gravity along x drives the flow)");
  return p;
}

toml::table SceneTraits<VerticalChute>::echo(const VerticalChute& p) {
  return toml::table{{"W", p.W}, {"P_wall", p.P_wall}, {"g", p.g}};
}

UserProfile SceneTraits<UserProfile>::read(const common::Section& t, const fs::path& base_dir) {
  const fs::path file(t.filename("file"));
  UserProfile p = read_profile_csv((file.is_absolute() ? file : base_dir / file).string());
  p.gz = within(t, "gz", t.number("gz"), bounds::gravity, "a gravity");
  return p;
}

toml::table SceneTraits<UserProfile>::echo(const UserProfile& p) {
  return toml::table{{"file", p.source}, {"gz", p.gz}};
}

namespace {

template <class F>
void for_each_type(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f(std::type_identity<std::variant_alternative_t<I, SceneParams>>{}), ...);
  }(std::make_index_sequence<std::variant_size_v<SceneParams>>{});
}

}  // namespace

std::vector<std::string> scene_names() {
  std::vector<std::string> names;
  for_each_type([&]<class S>(std::type_identity<S>) { names.emplace_back(SceneTraits<S>::name); });
  return names;
}

SceneParams read_scene_params(const std::string& kind, const common::Section& t, const fs::path& base_dir) {
  std::optional<SceneParams> p;
  for_each_type([&]<class S>(std::type_identity<S>) {
    if (kind == SceneTraits<S>::name) p = SceneTraits<S>::read(t, base_dir);
  });
  if (!p) throw std::invalid_argument("no scene type is named '" + kind + "'");
  return *std::move(p);
}

toml::table echo_scene_params(const SceneParams& p) {
  return std::visit([](const auto& s) { return SceneTraits<std::decay_t<decltype(s)>>::echo(s); }, p);
}

}  // namespace segflux::scenes
