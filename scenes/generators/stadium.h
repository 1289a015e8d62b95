#pragma once
/// Teapot-in-a-stadium test scene (Haines's name for the pathology of uniform and depth-capped
/// structures): one huge triangle and a dense cluster of tiny ones far from it (issue 21).
#include "core/scene.h"

#include <string>

namespace accelbench {

/// `stadium:N[:SEED]`: one triangle about 10^6 units wide (the floor y = -100 of the cluster,
/// spanning x, z in [-5e5, 5e5]) and N random triangles with edges ~10^-3 inside the unit cube
/// [0, 1]^3; the camera frames the cluster, so primary rays are aimed at it. Deterministic in
/// SEED (default 1). Throws UsageError on a bad spec.
Scene generate_stadium(const std::string& spec);

} // namespace accelbench
