/// A plugin referencing a function the host does not have (test fixture): loading must fail.
#include "accel/api/registry.h"

void accelbench_function_the_host_does_not_have();

namespace {

using namespace accelbench;

class NeedsMissing final : public Accelerator {
public:
    explicit NeedsMissing(const Params&) {}
    void build(const PrimitiveSet&) override { accelbench_function_the_host_does_not_have(); }
    bool intersect(Ray&, Hit&, TraversalStats*) const override { return false; }
    bool occluded(const Ray&, TraversalStats*) const override { return false; }
    Bounds3f bounds() const override { return {}; }
    AccelInfo info() const override { return {}; }
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR(NeedsMissing, "needs_missing", "test fixture: undefined symbol",
                                kCapTriangles, {});
