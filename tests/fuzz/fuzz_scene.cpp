// Fuzz target: a scene file — the strict TOML reader (common::Document) and every
// scene type's reader (scenes::read_scene_params), as `segflux predict` reads them.
// A refusal is any std::exception; anything else (a crash, a sanitizer report, an
// exception of another type) is a finding.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "segflux/common/config.hpp"
#include "segflux/scenes/traits.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto doc = segflux::common::Document::parse(text, "fuzz.toml");
    const auto root = doc.root();
    const std::string kind = root.choice("scene", segflux::scenes::scene_names());
    (void)segflux::scenes::read_scene_params(kind, root.table(kind), "/nonexistent-fuzz-dir");
    doc.finish();
  } catch (const std::exception&) {
  }
  return 0;
}
