#pragma once
/// Summaries of repeated measurements: Google Benchmark's aggregates and a distribution-free
/// interval for the median of paired ratios.
#include <cstddef>
#include <vector>

namespace accelbench {

/// What Google Benchmark's --benchmark_repetitions reports per benchmark (mean, median, sample
/// standard deviation, coefficient of variation = stddev / mean).
struct Aggregates {
    double mean = 0.0;
    double median = 0.0;
    double stddev = 0.0;
    double cv = 0.0;
};
/// Aggregates of `values` (at least one; stddev and cv are 0 for one value).
Aggregates aggregate(std::vector<double> values);

/// Median of `values` (at least one) with an order-statistic confidence interval.
struct MedianInterval {
    double median = 0.0;
    double low = 0.0;   ///< order statistic x_(k)
    double high = 0.0;  ///< order statistic x_(n+1-k)
    double level = 0.0; ///< exact coverage of [low, high] for the median: 1 - 2 P(B <= k-1)
    size_t rank = 0;    ///< k (1-based); 0 for fewer than two values (no interval)
};
/// The distribution-free interval for the median of i.i.d. values (e.g. Conover, "Practical
/// Nonparametric Statistics", sec. 3.2): [x_(k), x_(n+1-k)] with the largest k whose coverage
/// 1 - 2 P(Binomial(n, 1/2) <= k - 1) is at least `nominal`; when even k = 1 covers less (n <= 5
/// for 95 %: n = 5 gives 93.75 %), k = 1 and `level` says how much it covers.
MedianInterval median_interval(std::vector<double> values, double nominal = 0.95);

} // namespace accelbench
