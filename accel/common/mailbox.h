#pragma once
/// Per-ray mailbox (Amanatides & Woo 1987; Kirk & Arvo): a direct-mapped cache of the primitive
/// ids a ray has already tested, for structures that reference a primitive from several cells.
/// It lives on the caller's stack, so a const accelerator keeps no shared mutable state.
/// Skipping a re-test never changes a result: the ray's tmax only shrinks between two tests.
#include "core/primitive_set.h"

#include <algorithm>
#include <cstdint>

namespace accelbench {

struct Mailbox {
    static constexpr uint32_t kSlots = 64;
    uint32_t ids[kSlots];
    Mailbox() { std::fill(ids, ids + kSlots, kNoPrimitive); }
    /// True if `prim` was tested before (then skip it); otherwise remembers it.
    bool seen(uint32_t prim) {
        uint32_t& slot = ids[(prim * 2654435761u) >> 26]; // Fibonacci hashing onto 64 slots
        if (slot == prim) return true;
        slot = prim;
        return false;
    }
};

} // namespace accelbench
