#pragma once
// Everything segflux needs to turn local state into a segregation flux, as one
// value: the rheology μ(I), φ(I); the tables F(μ,R), G(μ,R) of eq. (3.3); the
// drag coefficient C_d(I,R) and the diffusivity a(I). Any table may be absent —
// a scene needs only what it uses and names the missing table when it needs it.
//
// The law file (HDF5) stores one LawSet; its schema is documented in README.md
// ("Law file") and in law_file.cpp.
#include <optional>
#include <string>

#include "segflux/laws/rheology.hpp"
#include "segflux/laws/table.hpp"

namespace segflux::laws {

struct Provenance {
  std::string source;       ///< e.g. "built-in: GFP 2016 fits" or the campaign file
  std::string command;      ///< command line that produced it
  std::string version;      ///< segflux version
  std::string date;         ///< ISO 8601 UTC
};

struct LawSet {
  Rheology rheology;
  std::optional<Table> F;       ///< F(μ, R), x = μ
  std::optional<Table> G;       ///< G(μ, R), x = μ
  std::optional<Table> drag;    ///< C_d(I, R), x = I
  std::optional<Table> diffusivity;  ///< a(I) = D/(γ̇ d²), x = I, ratio-independent
  bool provisional = true;      ///< true while any part is not DEM-calibrated
  std::string provisional_parts;  ///< human-readable: which parts are provisional and why
  Provenance provenance;

  /// The table by name ("F", "G", "drag", "diffusivity"); throws
  /// std::runtime_error "law set <source> has no <name> table" when absent.
  const Table& require(const std::string& name) const;
};

/// The built-in law: GFP 2016 fits at R = 4, the exact constraints at R = 1
/// (F = 1/φ(μ), G = 0), the provisional rheology, drag and diffusivity.
const LawSet& default_law_set();

/// Law file I/O (HDF5). write_law_file writes to a temporary name and renames.
/// Both throw std::runtime_error naming the file and the dataset on failure.
LawSet read_law_file(const std::string& path);
void write_law_file(const std::string& path, const LawSet& laws);

}  // namespace segflux::laws
