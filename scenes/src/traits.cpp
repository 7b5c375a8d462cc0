// Each scene type's reader and echo (traits.hpp), then the functions that pick
// the type by name over SceneParams.
#include "segflux/scenes/traits.hpp"

#include <optional>
#include <stdexcept>
#include <utility>
#include <variant>

#include "segflux/scenes/profile_csv.hpp"

namespace segflux::scenes {

namespace fs = std::filesystem;

PlaneShear SceneTraits<PlaneShear>::read(const common::Section& t, const fs::path&) {
  PlaneShear p;
  p.h = t.positive("h");
  p.P0 = t.positive("P0");
  p.V = t.positive("V");
  const auto g = t.numbers("g", 2);
  p.gx = g[0];
  p.gz = g[1];
  return p;
}

toml::table SceneTraits<PlaneShear>::echo(const PlaneShear& p) {
  return toml::table{{"h", p.h}, {"P0", p.P0}, {"V", p.V}, {"g", toml::array{p.gx, p.gz}}};
}

Chute SceneTraits<Chute>::read(const common::Section& t, const fs::path&) {
  Chute p;
  p.h = t.positive("h");
  p.theta_deg = t.positive("theta_deg");
  if (!(p.theta_deg < 90.0)) t.fail("theta_deg", "must be below 90");
  p.g = t.positive("g", 9.81);
  return p;
}

toml::table SceneTraits<Chute>::echo(const Chute& p) {
  return toml::table{{"h", p.h}, {"theta_deg", p.theta_deg}, {"g", p.g}};
}

VerticalChute SceneTraits<VerticalChute>::read(const common::Section& t, const fs::path&) {
  VerticalChute p;
  p.W = t.positive("W");
  p.P_wall = t.positive("P_wall");
  p.g = t.number("g", 9.81);
  if (p.g == 0.0) t.fail("g", "must be non-zero (gravity along x drives the flow)");
  return p;
}

toml::table SceneTraits<VerticalChute>::echo(const VerticalChute& p) {
  return toml::table{{"W", p.W}, {"P_wall", p.P_wall}, {"g", p.g}};
}

UserProfile SceneTraits<UserProfile>::read(const common::Section& t, const fs::path& base_dir) {
  const fs::path file(t.string("file"));
  UserProfile p = read_profile_csv((file.is_absolute() ? file : base_dir / file).string());
  p.gz = t.number("gz");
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
