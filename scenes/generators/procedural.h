#pragma once
/// Procedural test scenes for scaling studies: random triangle soups and tessellated spheres.
#include "core/scene.h"

#include <cstdint>
#include <string>

namespace accelbench {

/// `soup:N[:SEED]`: N random triangles in the unit cube, edge lengths ~ N^(-1/3) (so density is
/// constant as N grows), a camera framing the cube and one light. Deterministic in SEED.
Scene generate_soup(size_t triangles, uint64_t seed);

/// `sphere:N`: a closed unit sphere tessellated into about N triangles (latitude-longitude
/// grid), a camera and one light: a 1M-triangle procedural mesh is `sphere:1000000`.
Scene generate_tessellated_sphere(size_t triangles);

/// Scene for a procedural spec "soup:..." or "sphere:..."; throws UsageError on a bad spec.
/// Returns false when `spec` is not a procedural spec.
bool generate_procedural(const std::string& spec, Scene& out);

} // namespace accelbench
