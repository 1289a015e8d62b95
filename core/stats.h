#pragma once
/// Traversal counters. Accelerators update them only when given a non-null pointer, through a
/// compile-time flag so that the counting path costs nothing when statistics are off.
#include <cstdint>

namespace accelbench {

/// Work done by one or more queries (Havran's N_TS and N_IT).
struct TraversalStats {
    uint64_t traversal_steps = 0;    ///< inner nodes or cells visited (N_TS)
    uint64_t leaves_visited = 0;     ///< leaves or non-empty cells visited
    uint64_t intersection_tests = 0; ///< ray-primitive tests (N_IT)

    TraversalStats& operator+=(const TraversalStats& o) {
        traversal_steps += o.traversal_steps;
        leaves_visited += o.leaves_visited;
        intersection_tests += o.intersection_tests;
        return *this;
    }
};

/// Counter updates that vanish when kStats is false.
template <bool kStats> struct StatsCounter {
    TraversalStats* stats;
    void step() const {
        if constexpr (kStats) ++stats->traversal_steps;
    }
    void leaf() const {
        if constexpr (kStats) ++stats->leaves_visited;
    }
    void test(uint64_t n = 1) const {
        if constexpr (kStats) stats->intersection_tests += n;
    }
};

} // namespace accelbench
