/// Exact path of TriangleTest::Exact on floating-point expansions (Shewchuk 1997: Two-Sum,
/// Dekker's Two-Product, Grow-Expansion, Scale-Expansion and Compress, written from the paper's
/// descriptions). Compiled with -ffp-contract=off like the rest of the project, which these
/// error-free transformations rely on.
#include "core/exact.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace accelbench::exact {
namespace {

std::atomic<unsigned long long> g_slow_calls{0};

/// x + y == a + b exactly, x = fl(a + b).
inline void two_sum(double a, double b, double& x, double& y) {
    x = a + b;
    const double bv = x - a;
    const double av = x - bv;
    y = (a - av) + (b - bv);
}
/// As two_sum, for |a| >= |b| (or a == 0).
inline void fast_two_sum(double a, double b, double& x, double& y) {
    x = a + b;
    y = b - (x - a);
}
/// Dekker's split of a 53-bit double into two 26-bit halves.
inline void split(double a, double& hi, double& lo) {
    const double c = 134217729.0 * a; // 2^27 + 1
    const double big = c - a;
    hi = c - big;
    lo = a - hi;
}
/// x + y == a * b exactly, x = fl(a * b).
inline void two_product(double a, double b, double& x, double& y) {
    x = a * b;
    double ah, al, bh, bl;
    split(a, ah, al);
    split(b, bh, bl);
    const double e1 = x - ah * bh;
    const double e2 = e1 - al * bh;
    const double e3 = e2 - ah * bl;
    y = al * bl - e3;
}

/// A non-overlapping expansion, terms in increasing magnitude, no zero terms (empty = 0).
struct Expansion {
    std::vector<double> terms;

    Expansion() = default;
    explicit Expansion(double a) {
        if (a != 0.0) terms.push_back(a);
    }
    /// a - b exactly (two terms at most).
    static Expansion difference(double a, double b) {
        Expansion e;
        double x, y;
        two_sum(a, -b, x, y);
        if (y != 0.0) e.terms.push_back(y);
        if (x != 0.0) e.terms.push_back(x);
        return e;
    }
    int sign() const { return terms.empty() ? 0 : (terms.back() > 0.0 ? 1 : -1); }
    /// Sum of the terms (correct to about one rounding after compress()).
    double approx() const {
        double s = 0.0;
        for (double t : terms) s += t;
        return s;
    }
    Expansion negated() const {
        Expansion e = *this;
        for (double& t : e.terms) t = -t;
        return e;
    }
};

/// Shewchuk's Compress: the same value in as few terms as the greedy renormalisation gives.
Expansion compress(const Expansion& e) {
    const size_t n = e.terms.size();
    if (n <= 1) return e;
    std::vector<double> g(n);
    size_t bottom = n - 1;
    double q = e.terms[n - 1];
    for (size_t k = n - 1; k-- > 0;) {
        double sum, err;
        fast_two_sum(q, e.terms[k], sum, err);
        if (err != 0.0) {
            g[bottom--] = sum;
            q = err;
        } else {
            q = sum;
        }
    }
    g[bottom] = q;
    Expansion h;
    q = g[bottom];
    for (size_t k = bottom + 1; k < n; ++k) {
        double sum, err;
        fast_two_sum(g[k], q, sum, err);
        if (err != 0.0) h.terms.push_back(err);
        q = sum;
    }
    if (q != 0.0) h.terms.push_back(q);
    return h;
}

/// e + b (Grow-Expansion with zero elimination).
void grow(Expansion& e, double b) {
    std::vector<double> out;
    out.reserve(e.terms.size() + 1);
    double q = b;
    for (double t : e.terms) {
        double sum, err;
        two_sum(q, t, sum, err);
        if (err != 0.0) out.push_back(err);
        q = sum;
    }
    if (q != 0.0) out.push_back(q);
    e.terms.swap(out);
}

Expansion operator+(const Expansion& e, const Expansion& f) {
    Expansion h = e;
    for (double t : f.terms) grow(h, t);
    return compress(h);
}
Expansion operator-(const Expansion& e, const Expansion& f) {
    return e + f.negated();
}

/// e * b (Scale-Expansion with zero elimination).
Expansion scale(const Expansion& e, double b) {
    Expansion h;
    if (e.terms.empty() || b == 0.0) return h;
    double q, low;
    two_product(e.terms[0], b, q, low);
    if (low != 0.0) h.terms.push_back(low);
    for (size_t k = 1; k < e.terms.size(); ++k) {
        double p1, p0, sum, err;
        two_product(e.terms[k], b, p1, p0);
        two_sum(q, p0, sum, err);
        if (err != 0.0) h.terms.push_back(err);
        fast_two_sum(p1, sum, q, err);
        if (err != 0.0) h.terms.push_back(err);
    }
    if (q != 0.0) h.terms.push_back(q);
    return h;
}

Expansion operator*(const Expansion& e, const Expansion& f) {
    Expansion h;
    for (double t : f.terms) h = h + scale(e, t);
    return h;
}

struct Vec3e {
    Expansion x, y, z;
};

Vec3e difference(const Vec3f& a, const Vec3f& b) {
    return {Expansion::difference(a.x, b.x), Expansion::difference(a.y, b.y),
            Expansion::difference(a.z, b.z)};
}
Vec3e cross(const Vec3e& a, const Vec3e& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Expansion dot(const Vec3f& a, const Vec3e& b) {
    return scale(b.x, a.x) + scale(b.y, a.y) + scale(b.z, a.z);
}
Expansion dot(const Vec3e& a, const Vec3e& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

/// The exact U, V, W, D and N of core/exact.h.
struct Terms {
    Expansion u, v, w, d, n;
};
Terms terms(const Vec3f& o, const Vec3f& dir, const Vec3f& v0, const Vec3f& v1, const Vec3f& v2,
            bool edges) {
    const Vec3e a = difference(v0, o), b = difference(v1, o), c = difference(v2, o);
    const Vec3e cb = cross(c, b);
    Terms t;
    t.u = dot(dir, cb);
    t.v = dot(dir, cross(a, c));
    t.w = dot(dir, cross(b, a));
    t.d = t.u + t.v + t.w;
    t.n = dot(a, cb);
    if (!edges) t.u = t.v = t.w = Expansion();
    return t;
}

/// Sign of n/d - x (d != 0).
int compare_quotient(const Expansion& n, const Expansion& d, double x) {
    return (n - scale(d, x)).sign() * d.sign();
}

/// n/d (>= 0, d != 0) rounded to the nearest float, ties to even; +inf past the float range.
float round_quotient(const Expansion& n, const Expansion& d) {
    if (n.sign() == 0) return 0.0f;
    constexpr float kMax = std::numeric_limits<float>::max();
    const double two128 = std::ldexp(1.0, 128);
    const double guess = std::fabs(n.approx() / d.approx());
    float q = guess >= double(kMax) ? kMax : float(guess);
    auto even = [](float a, float b) { // of two neighbours, the one with an even significand
        uint32_t bits;
        std::memcpy(&bits, &a, sizeof bits);
        return (bits & 1u) == 0 ? a : b;
    };
    for (;;) {
        const double up = q == kMax ? two128 : double(next_up(q));
        const double hi = (double(q) + up) * 0.5; // exact: neighbours, 25 bits
        const int ch = compare_quotient(n, d, hi);
        if (ch > 0) {
            if (q == kMax) return kInf;
            q = next_up(q);
            continue;
        }
        if (ch == 0) return q == kMax ? kInf : even(q, next_up(q));
        if (q > 0.0f) {
            const float dn = next_down(q);
            const double lo = (double(dn) + double(q)) * 0.5;
            const int cl = compare_quotient(n, d, lo);
            if (cl < 0) {
                q = dn;
                continue;
            }
            if (cl == 0) return even(dn, q);
        }
        return q;
    }
}

} // namespace

bool triangle(const Vec3f& o, const Vec3f& dir, const Vec3f& v0, const Vec3f& v1, const Vec3f& v2,
              float tmin, ExactTriangleHit& out) {
    g_slow_calls.fetch_add(1, std::memory_order_relaxed);
    const Terms t = terms(o, dir, v0, v1, v2, true);
    const int su = t.u.sign(), sv = t.v.sign(), sw = t.w.sign();
    if ((su < 0 || sv < 0 || sw < 0) && (su > 0 || sv > 0 || sw > 0)) return false;
    const int sd = t.d.sign();
    if (sd == 0) return false; // in the plane, parallel to it, or a zero-area triangle
    if (compare_quotient(t.n, t.d, double(tmin)) < 0) return false;
    out.t = round_quotient(t.n, t.d);
    if (!std::isfinite(out.t)) return false;
    out.u = round_quotient(t.v, t.d);
    out.v = round_quotient(t.w, t.d);
    return true;
}

int compare_t(const Vec3f& o, const Vec3f& dir, const Vec3f& v0, const Vec3f& v1, const Vec3f& v2,
              float x) {
    g_slow_calls.fetch_add(1, std::memory_order_relaxed);
    const Terms t = terms(o, dir, v0, v1, v2, false);
    if (t.d.sign() == 0) return 0;
    return compare_quotient(t.n, t.d, double(x));
}

int compare_t(const Vec3f& o, const Vec3f& dir, const Vec3f* a, const Vec3f* b) {
    g_slow_calls.fetch_add(1, std::memory_order_relaxed);
    const Terms ta = terms(o, dir, a[0], a[1], a[2], false);
    const Terms tb = terms(o, dir, b[0], b[1], b[2], false);
    if (ta.d.sign() == 0 || tb.d.sign() == 0) return 0;
    // n_a / d_a - n_b / d_b has the sign of (n_a d_b - n_b d_a) * d_a * d_b.
    return (ta.n * tb.d - tb.n * ta.d).sign() * ta.d.sign() * tb.d.sign();
}

unsigned long long slow_calls() {
    return g_slow_calls.load(std::memory_order_relaxed);
}

} // namespace accelbench::exact
