#pragma once
/// The ray classes the cross-check and the bench trace: primary, shadow, secondary, random,
/// edges, and rays from a file. All generated from a seed, identical on every run.
#include "accel/api/accelerator.h"
#include "core/scene.h"

#include <string>
#include <vector>

namespace accelbench {

/// In a scene with motion (PrimitiveSet::has_motion) every generated ray gets a time in [0, 1]
/// from its own seeded stream (primary rays stratified over the shutter; ray 0 at time 0,
/// ray 1 at time 1); in a static scene every time is 0. Spawned rays keep their parent's time.

/// One named set of rays.
struct RaySet {
    std::string name;
    std::vector<Ray> rays;
    std::string note; ///< why a class is empty, e.g. "no lights"
};

/// Camera rays through random positions of the image.
std::vector<Ray> primary_rays(const Scene& scene, size_t count, uint64_t seed);
/// Origins uniform in the scene bounds, directions uniform on the sphere.
std::vector<Ray> random_rays(const Scene& scene, size_t count, uint64_t seed);
/// Rays aimed exactly at vertices and edges of random triangles, grazing rays along triangle
/// planes, and rays tangent to random spheres.
std::vector<Ray> edge_rays(const Scene& scene, size_t count, uint64_t seed);

/// Build the classes named in `names` ("primary", "shadow", "secondary", "random", "edges",
/// "file:PATH"), `count` rays each (shadow and secondary rays are spawned, by the integrator's
/// own rules, at the hits of primary rays traced with `reference`). Unknown names throw
/// UsageError.
std::vector<RaySet> make_ray_sets(const Scene& scene, const Accelerator& reference,
                                  const std::vector<std::string>& names, size_t count,
                                  uint64_t seed);

} // namespace accelbench
