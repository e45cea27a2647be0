#include "engine/stats/PowerLawTail.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace poreflow::engine::experiment {

TailSample TailSample::fromSorted(const std::vector<double>& u, const std::vector<double>& c) {
  TailSample s;
  std::size_t a = 0, b = 0;
  while (a < u.size() || b < c.size()) {
    const double tau = b >= c.size() || (a < u.size() && u[a] <= c[b]) ? u[a] : c[b];
    std::uint32_t d = 0, e = 0;
    while (a < u.size() && u[a] == tau) ++a, ++d;
    while (b < c.size() && c[b] == tau) ++b, ++e;
    s.tau_s.push_back(tau);
    s.log_tau.push_back(std::log(tau));
    s.complete.push_back(d);
    s.censored.push_back(e);
  }
  return s;
}

TailSample TailSample::withCounts(const std::vector<std::uint32_t>& complete_counts,
                                  const std::vector<std::uint32_t>& censored_counts) const {
  // Every value written, and kept by moving on only when drawn: a resample leaves about a third
  // of the values out at random, which a branch would mispredict.
  const std::size_t n = tau_s.size();
  TailSample s;
  s.tau_s.resize(n);
  s.log_tau.resize(n);
  s.complete.resize(n);
  s.censored.resize(n);
  std::size_t kept = 0;
  for (std::size_t k = 0; k < n; ++k) {
    s.tau_s[kept] = tau_s[k];
    s.log_tau[kept] = log_tau[k];
    s.complete[kept] = complete_counts[k];
    s.censored[kept] = censored_counts[k];
    kept += (complete_counts[k] | censored_counts[k]) != 0;
  }
  for (auto* v : {&s.tau_s, &s.log_tau}) v->resize(kept);
  for (auto* v : {&s.complete, &s.censored}) v->resize(kept);
  return s;
}

namespace {

// How far the searches' KS values may stray from the walk's: both take the Kaplan-Meier curve
// as a running product of up to N factors, each rounding by eps/2, the searches as a ratio of
// two such products from the first event, so they differ by at most ~2 N eps (2e-11 at
// N = 1e5, 2e-9 would take N = 1e7). A candidate is dropped on a search only when it loses by
// more than this; otherwise the walks decide, so the choice is that of the exhaustive scan.
constexpr double kSearchMargin = 1e-9;

/// Suffix sums and the Kaplan-Meier curve over the sample's distinct values (events e), from
/// which a candidate's alpha and its curve at any event cost O(1).
class TailScan {
 public:
  explicit TailScan(const TailSample& s);

  std::size_t events() const { return m_s.tau_s.size(); }
  std::uint64_t completeFrom(std::size_t e) const { return m_complete_from[e]; }
  bool censoredFrom(std::size_t e) const { return m_count_from[e] > m_complete_from[e]; }
  /// sum over the values >= tau_e of ln(tau / tau_e), the censored ones included.
  double logSumFrom(std::size_t e) const {
    return static_cast<double>(m_log_sum_from[e] - static_cast<long double>(m_count_from[e]) *
                                                       static_cast<long double>(m_s.log_tau[e] - m_s.log_tau[0]));
  }

  /// The KS distance of the fit (alpha, x_min = tau_s) to the Kaplan-Meier survival curve of
  /// the tail (the empirical CCDF when nothing is censored), checked on both sides of each jump
  /// and at censoring times: the curve is flat in between and the model decreasing, so the sup
  /// lies at those points.
  double walk(std::size_t s, double alpha) const;
  /// The KS distance of (alpha, x_min = tau_s) as the curve and the model at the events give
  /// it (within kSearchMargin of walk()), or, once some event reaches `threshold`, that event's
  /// deviation (the candidate cannot win). Searched over intervals of events:
  /// between events p < q the curve lies in [S(q-), S(p+)] and the model in [M(q), M(p)],
  /// which bounds the deviation inside, so that most intervals are never opened. It starts at
  /// the event where the last search found its largest deviation, which the next candidate
  /// (a neighbouring x_min) usually shares.
  double search(std::size_t s, double alpha, double threshold);
  /// How many of the candidates (events s[0..count), alphas a) lose at search()'s first check,
  /// counted from the first up to the first that does not: the same arithmetic as search(),
  /// batched because nearly every candidate loses there and their checks are independent.
  std::size_t losingAtFirstCheck(const std::size_t* s, const double* a, std::size_t count, double threshold) const;

 private:
  // The tail's curve is the whole sample's from x_min on, rescaled: the numbers at risk at
  // and above x_min are the same.
  double survBefore(std::size_t s, std::size_t e) const { return m_km[e] / m_km[s]; }
  double survAfter(std::size_t s, std::size_t e) const { return m_km[e + 1] / m_km[s]; }
  double model(std::size_t s, std::size_t e, double alpha) const {
    return std::exp(-alpha * (m_s.log_tau[e] - m_s.log_tau[s]));
  }
  /// An event of a search with its model value, kept so that a bound costs no exp.
  struct Point {
    std::size_t e;
    double model;
  };
  Point at(std::size_t s, std::size_t e, double alpha) const { return {e, model(s, e, alpha)}; }
  double deviation(std::size_t s, const Point& x) const {
    return std::max(std::abs(survBefore(s, x.e) - x.model), std::abs(survAfter(s, x.e) - x.model));
  }
  /// The event search() checks first: the hint if it lies inside the tail, else s itself.
  Point firstPoint(std::size_t s, double alpha) const {
    const bool hinted = m_hint > s && m_hint + 1 < events();
    return hinted ? at(s, m_hint, alpha) : Point{s, 1.0};
  }
  /// Bounds the deviation at the events strictly between p and q.
  double bound(std::size_t s, const Point& p, const Point& q) const {
    return std::max(survAfter(s, p.e) - q.model, p.model - survBefore(s, q.e));
  }

  const TailSample& m_s;
  std::vector<std::uint64_t> m_count_from, m_complete_from;  // values >= tau_e
  std::vector<long double> m_log_sum_from;                   // sum over values >= tau_e of ln(tau / tau_0)
  std::vector<double> m_km;                                  // product over e' < e of (1 - d_e' / n_e')
  std::size_t m_hint = 0;                                    // where the last search found its deviation
  struct Interval {
    double bound;
    Point p, q;
  };
  std::vector<Interval> m_open;  // the search's stack, kept for its storage
};

TailScan::TailScan(const TailSample& s)
    : m_s(s),
      m_count_from(events() + 1, 0),
      m_complete_from(events() + 1, 0),
      m_log_sum_from(events() + 1, 0.0L),
      m_km(events() + 1, 1.0) {
  const std::size_t n = events();
  for (std::size_t e = n; e-- > 0;) {
    const std::uint64_t here = std::uint64_t{s.complete[e]} + s.censored[e];
    m_count_from[e] = m_count_from[e + 1] + here;
    m_complete_from[e] = m_complete_from[e + 1] + s.complete[e];
    m_log_sum_from[e] =
        m_log_sum_from[e + 1] + static_cast<long double>(here) * static_cast<long double>(s.log_tau[e] - s.log_tau[0]);
  }
  for (std::size_t e = 0; e < n; ++e)
    m_km[e + 1] = m_km[e] * (1.0 - static_cast<double>(s.complete[e]) / static_cast<double>(m_count_from[e]));
}

double TailScan::walk(std::size_t s, double alpha) const {
  const double lx = m_s.log_tau[s];
  double surv = 1, d_ks = 0;
  auto at_risk = static_cast<double>(m_count_from[s]);
  for (std::size_t e = s; e < events(); ++e) {
    const double model = std::exp(-alpha * (m_s.log_tau[e] - lx));
    d_ks = std::max(d_ks, std::abs(surv - model));
    if (m_s.complete[e] > 0) {
      surv *= 1.0 - static_cast<double>(m_s.complete[e]) / at_risk;
      d_ks = std::max(d_ks, std::abs(surv - model));
    }
    at_risk -= static_cast<double>(m_s.complete[e] + m_s.censored[e]);
  }
  return d_ks;
}

double TailScan::search(std::size_t s, double alpha, double threshold) {
  // Most candidates lose, and at the event where the last one peaked, or at the first or the
  // last event: those first, before any interval is opened.
  const std::size_t last = events() - 1;
  const Point first{s, 1.0}, hint = firstPoint(s, alpha);
  double top = deviation(s, hint);
  std::size_t top_event = hint.e;
  if (top >= threshold) return top;
  const Point end = at(s, last, alpha);
  const double at_first = deviation(s, first), at_end = deviation(s, end);
  if (std::max(at_first, at_end) > top) {
    top = std::max(at_first, at_end);
    top_event = at_first >= at_end ? s : last;
    if (top >= threshold) return top;
  }
  // Depth first, the half with the larger bound next: the final top is the largest deviation
  // whatever the order (an interval is closed only when its bound is at most the top then), and
  // a stack costs less than a heap; the hint has usually set the top near its final value.
  m_open.clear();
  auto open = [&](const Point& p, const Point& q) {
    if (q.e - p.e < 2) return;
    if (const double b = bound(s, p, q); b > top) m_open.push_back({b, p, q});
  };
  open(first, hint);
  open(hint, end);
  while (top < threshold && !m_open.empty()) {
    const Interval i = m_open.back();
    m_open.pop_back();
    if (i.bound <= top) continue;
    const Point mid = at(s, i.p.e + (i.q.e - i.p.e) / 2, alpha);
    if (const double d = deviation(s, mid); d > top) top = d, top_event = mid.e;
    const std::size_t before = m_open.size();
    open(i.p, mid);
    open(mid, i.q);
    if (m_open.size() == before + 2 && m_open[before].bound > m_open[before + 1].bound)
      std::swap(m_open[before], m_open[before + 1]);
  }
  m_hint = top_event;
  return top;
}

std::size_t TailScan::losingAtFirstCheck(const std::size_t* s, const double* a, std::size_t count,
                                         double threshold) const {
  constexpr std::size_t kBlock = 8;
  std::size_t done = 0;
  while (done < count) {
    const std::size_t n = std::min(kBlock, count - done);
    double d[kBlock];
    for (std::size_t i = 0; i < n; ++i) d[i] = deviation(s[done + i], firstPoint(s[done + i], a[done + i]));
    for (std::size_t i = 0; i < n; ++i, ++done)
      if (!(d[i] >= threshold)) return done;
  }
  return done;
}

/// The scan over the x_min candidates: the best so far, its ks_distance from the searches (within
/// kSearchMargin of the walk's) until run() ends with the walk's.
class CandidateScan {
 public:
  CandidateScan(const TailSample& sample, int min_tail) : m_sample(sample), m_scan(sample) {
    for (std::size_t e = 0; e < m_scan.events(); ++e) {
      if (sample.complete[e] == 0) continue;
      if (m_scan.completeFrom(e) < static_cast<std::uint64_t>(min_tail)) break;
      // All tail values at x_min: alpha unbounded.
      if (e + 1 < m_scan.events() && m_scan.logSumFrom(e) > 0) m_candidates.push_back(e);
    }
  }

  /// Every candidate, combs of them first: one over all, then ever finer ones over the bracket
  /// around the best so far, so that the threshold is near the least KS distance before the
  /// rest are scanned and nearly all of them lose at their first event.
  std::optional<PowerLawFit> run() {
    const std::size_t m = m_candidates.size();
    if (m == 0) return std::nullopt;
    std::vector<bool> done(m, false);
    for (std::size_t lo = 0, hi = m - 1;;) {
      for (std::size_t q = 0; q < kComb; ++q) {
        const std::size_t j = lo + (hi - lo) * q / (kComb - 1);
        if (!done[j]) consider(m_candidates[j]);
        done[j] = true;
      }
      if (hi - lo < kComb) break;  // the comb took every candidate in the bracket
      const std::size_t step = (hi - lo) / (kComb - 1) + 1;
      const auto best = static_cast<std::size_t>(
          std::lower_bound(m_candidates.begin(), m_candidates.end(), m_best_event) - m_candidates.begin());
      lo = best > lo + step ? best - step : lo;
      hi = std::min(hi, best + step);
    }
    std::vector<std::size_t> rest;
    std::vector<double> rest_alpha;
    for (std::size_t j = 0; j < m; ++j)
      if (!done[j]) rest.push_back(m_candidates[j]), rest_alpha.push_back(alphaAt(m_candidates[j]));
    for (std::size_t j = 0; j < rest.size();) {
      j += m_scan.losingAtFirstCheck(&rest[j], &rest_alpha[j], rest.size() - j, m_best->ks_distance + kSearchMargin);
      if (j < rest.size()) consider(rest[j++]);
    }
    m_best->ks_distance = m_best_ks_walk ? *m_best_ks_walk : m_scan.walk(m_best_event, m_best->alpha);
    return m_best;
  }

 private:
  static constexpr std::size_t kComb = 32;
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  double alphaAt(std::size_t e) const { return static_cast<double>(m_scan.completeFrom(e) - 1) / m_scan.logSumFrom(e); }

  /// Replaces the best when the candidate wins by more than the margin on the searches, or on
  /// the walks within it (ties: the smaller x_min, more data, wins): the exhaustive scan's choice.
  void consider(std::size_t e) {
    const std::uint64_t k = m_scan.completeFrom(e);
    const double alpha = alphaAt(e);
    const double ks = m_scan.search(e, alpha, m_best ? m_best->ks_distance + kSearchMargin : kInf);
    if (m_best && ks >= m_best->ks_distance + kSearchMargin) return;
    std::optional<double> ks_walk;
    if (m_best && ks > m_best->ks_distance - kSearchMargin) {
      if (!m_best_ks_walk) m_best_ks_walk = m_scan.walk(m_best_event, m_best->alpha);
      ks_walk = m_scan.walk(e, alpha);
      if (*ks_walk > *m_best_ks_walk || (*ks_walk == *m_best_ks_walk && e > m_best_event)) return;
    }
    m_best = PowerLawFit{alpha, m_sample.tau_s[e], ks, static_cast<int>(k), m_scan.censoredFrom(e)};
    m_best_event = e;
    m_best_ks_walk = ks_walk;
  }

  const TailSample& m_sample;
  TailScan m_scan;
  std::vector<std::size_t> m_candidates;
  std::optional<PowerLawFit> m_best;
  std::size_t m_best_event = 0;
  std::optional<double> m_best_ks_walk;  // the best's KS distance on the walk, once a near tie asked
};

}  // namespace

std::optional<PowerLawFit> fitTail(const TailSample& sample, int min_tail) {
  if (sample.tau_s.empty()) return std::nullopt;
  return CandidateScan(sample, min_tail).run();
}

}  // namespace poreflow::engine::experiment
