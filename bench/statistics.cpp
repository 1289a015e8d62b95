#include "bench/statistics.h"

#include "core/errors.h"

#include <algorithm>
#include <cmath>

namespace accelbench {

namespace {

double median_of_sorted(const std::vector<double>& v) {
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// P(Binomial(n, 1/2) <= j), summed exactly enough in double for the n of a benchmark.
double binomial_half_cdf(size_t n, size_t j) {
    double term = std::ldexp(1.0, -int(n)); // C(n, 0) / 2^n
    double sum = term;
    for (size_t i = 1; i <= j; ++i) {
        term *= double(n - i + 1) / double(i);
        sum += term;
    }
    return sum;
}

} // namespace

Aggregates aggregate(std::vector<double> values) {
    ACCELBENCH_CHECK_OP(values.size(), >, size_t(0));
    Aggregates a;
    double sum = 0.0;
    for (double v : values) sum += v;
    a.mean = sum / double(values.size());
    std::sort(values.begin(), values.end());
    a.median = median_of_sorted(values);
    if (values.size() > 1) {
        double sq = 0.0;
        for (double v : values) sq += (v - a.mean) * (v - a.mean);
        a.stddev = std::sqrt(sq / double(values.size() - 1));
        a.cv = a.mean != 0.0 ? a.stddev / a.mean : 0.0;
    }
    return a;
}

MedianInterval median_interval(std::vector<double> values, double nominal) {
    ACCELBENCH_CHECK_OP(values.size(), >, size_t(0));
    std::sort(values.begin(), values.end());
    MedianInterval m;
    const size_t n = values.size();
    m.median = median_of_sorted(values);
    m.low = m.high = m.median;
    if (n < 2) return m;
    size_t k = 1;
    while (k + 1 <= n / 2 && 1.0 - 2.0 * binomial_half_cdf(n, k) >= nominal) ++k;
    m.rank = k;
    m.low = values[k - 1];
    m.high = values[n - k];
    m.level = 1.0 - 2.0 * binomial_half_cdf(n, k - 1);
    return m;
}

} // namespace accelbench
