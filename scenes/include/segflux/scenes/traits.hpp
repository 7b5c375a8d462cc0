#pragma once
// One place per scene type: its name, its reader and its echo.
//   name  the `scene = "..."` of a scene file, the table [name] holding its
//         parameters, SceneResult::kind (summary.toml `scene`) and the scene's
//         name in `segflux bench solvers`;
//   read  its parameters from that table, every key through common::Section
//         (an unread key is an error at Document::finish; every message is
//         "file:line: key = value: why"); a relative file name is taken
//         relative to base_dir (the scene file's folder);
//   echo  the parameters as used (defaults filled in, paths resolved), written
//         under [name] into summary.toml and profile.h5.
// A new scene type: its struct in scene.hpp (appended to SceneParams), its
// SceneTraits here (definitions in src/traits.cpp), its detail::mechanics()
// overload (src/mechanics.hpp), and a hand-derived test in tests/scenes/.
#include <filesystem>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "segflux/common/config.hpp"
#include "segflux/scenes/scene.hpp"

namespace segflux::scenes {

template <class S>
struct SceneTraits;

template <>
struct SceneTraits<PlaneShear> {
  static constexpr const char* name = "plane_shear";
  static PlaneShear read(const common::Section& t, const std::filesystem::path& base_dir);
  static toml::table echo(const PlaneShear& p);
};

template <>
struct SceneTraits<Chute> {
  static constexpr const char* name = "chute";
  static Chute read(const common::Section& t, const std::filesystem::path& base_dir);
  static toml::table echo(const Chute& p);
};

template <>
struct SceneTraits<VerticalChute> {
  static constexpr const char* name = "vertical_chute";
  static VerticalChute read(const common::Section& t, const std::filesystem::path& base_dir);
  static toml::table echo(const VerticalChute& p);
};

template <>
struct SceneTraits<UserProfile> {
  static constexpr const char* name = "profile";
  /// [profile] file (the CSV, scenes/profile_csv.hpp) and gz.
  static UserProfile read(const common::Section& t, const std::filesystem::path& base_dir);
  static toml::table echo(const UserProfile& p);
};

/// The names of the SceneParams types, in their order.
std::vector<std::string> scene_names();

/// The parameters of the scene type named `kind` read from its table `t`;
/// std::invalid_argument if no type has that name.
SceneParams read_scene_params(const std::string& kind, const common::Section& t,
                              const std::filesystem::path& base_dir);

/// SceneTraits<type of p>::echo(p).
toml::table echo_scene_params(const SceneParams& p);

}  // namespace segflux::scenes
