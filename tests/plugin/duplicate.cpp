/// A plugin registering a name the host already has (test fixture).
#include "accel/api/registry.h"

namespace {

using namespace accelbench;

class Dummy final : public Accelerator {
public:
    explicit Dummy(const Params&) {}
    void build(const PrimitiveSet&) override {}
    bool intersect(Ray&, Hit&, TraversalStats*) const override { return false; }
    bool occluded(const Ray&, TraversalStats*) const override { return false; }
    Bounds3f bounds() const override { return {}; }
    AccelInfo info() const override { return {}; }
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR(Dummy, "linear", "test fixture: duplicate name", kCapTriangles, {});
