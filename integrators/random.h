#pragma once
/// Counter-based random numbers: every value derives from (seed, pixel, sample, bounce, stream),
/// so images are identical for any thread count and any ray order.
#include <cstdint>

namespace accelbench {

/// SplitMix64 finaliser (Steele, Lea, Flood 2014), used as a hash.
inline uint64_t mix64(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/// A small generator seeded from the sample's coordinates.
class SampleRng {
public:
    SampleRng(uint64_t seed, uint64_t pixel, uint32_t sample, uint32_t bounce)
        : m_state(mix64(mix64(mix64(seed) ^ pixel) ^ (uint64_t(sample) << 32 | bounce))) {}
    /// Uniform float in [0, 1).
    float next() {
        m_state = mix64(m_state);
        return float(m_state >> 40) * (1.0f / 16777216.0f);
    }

private:
    uint64_t m_state;
};

} // namespace accelbench
