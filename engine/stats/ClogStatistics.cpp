#include "engine/stats/ClogStatistics.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/core/Rng.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/stats/PowerLawTail.hpp"
#include "engine/stats/RadixSort.hpp"

namespace poreflow::engine::experiment {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

// Clogs and avalanches of the exits at one threshold.
struct Segmentation {
  std::vector<double> clogs;            // complete clog durations, time order
  std::vector<std::size_t> clog_after;  // clog k lies between exits clog_after[k] and +1
  std::optional<double> censored;
  std::vector<std::size_t> avalanches;
  std::size_t first = 0, last = 0;
};

Segmentation segment(const std::vector<double>& t, double t_end, std::optional<double> t_c, bool arrested) {
  Segmentation s;
  const std::size_t n = t.size();
  if (t_c) {
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double g = t[i + 1] - t[i];
      if (g > *t_c) {
        s.clogs.push_back(g);
        s.clog_after.push_back(i);
      }
    }
  }
  const double tail = t_end - t.back();
  if (arrested || (t_c && tail > *t_c)) s.censored = tail;
  // Avalanche boundaries: every clog, and the open clog after the last exit.
  std::vector<std::size_t> b = s.clog_after;
  if (s.censored) b.push_back(n - 1);
  if (b.empty()) {
    s.first = n;  // one avalanche cut at the start and (no clog ends it) at the end: counted once
    return s;
  }
  s.first = b.front() + 1;
  for (std::size_t k = 0; k + 1 < b.size(); ++k) s.avalanches.push_back(b[k + 1] - b[k]);
  s.last = n - 1 - b.back();
  return s;
}

/// Fits of independent samples side by side, one per thread (the caller's included), each
/// writing only its own slot: the results do not depend on the number of threads.
class FitBatches {
 public:
  /// threads >= 1; no more slots than `samples`, the most that are ever fitted at once.
  FitBatches(int threads, int samples) : m_slots(std::max(1, std::min(threads, samples))), m_pool(m_slots) {}
  int slots() const { return m_slots; }
  /// fit(k) for k in [0, n), n <= slots(). An exception (a fit allocates) is caught on its
  /// thread, which must not throw, and the first is rethrown here once every fit has ended.
  void run(std::size_t n, const std::function<void(std::size_t)>& fit) {
    std::vector<std::exception_ptr> failed(n);
    auto guarded = [&](std::size_t k) {
      try {
        fit(k);
      } catch (...) {
        failed[k] = std::current_exception();
      }
    };
    m_pool.parallelFor(n, [&](std::size_t begin, std::size_t end, int) {  // one slot: here, inline
      for (std::size_t k = begin; k < end; ++k) guarded(k);
    });
    for (const auto& e : failed)
      if (e) std::rethrow_exception(e);
  }

 private:
  int m_slots;
  ThreadPool m_pool;
};

// The fit on sorted uncensored u and sorted censored c (see PowerLawFit).
std::optional<PowerLawFit> fitSorted(const std::vector<double>& u, const std::vector<double>& c, int min_tail) {
  return fitTail(TailSample::fromSorted(u, c), min_tail);
}

void checkDurations(const std::vector<double>& v, const char* what) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]) || !(v[i] > 0))
      throw InputError(std::string(what) + "[" + std::to_string(i) + "] = " + num(v[i]) + " must be finite and > 0");
}

// Type-7 (linear interpolation) quantile of sorted v.
double quantile(const std::vector<double>& v, double p) {
  const double h = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::size_t drawIndex(Rng& rng, std::size_t n) {
  return std::min(n - 1, static_cast<std::size_t>(rng.uniform() * static_cast<double>(n)));
}

std::optional<double> alphaAt(const std::vector<double>& t, double t_end, double t_c, bool arrested, int min_tail) {
  const Segmentation s = segment(t, t_end, t_c, arrested);
  std::vector<double> c;
  if (s.censored && *s.censored > 0) c.push_back(*s.censored);
  std::vector<double> u = s.clogs;
  std::sort(u.begin(), u.end());
  const auto f = fitSorted(u, c, min_tail);
  if (!f) return std::nullopt;
  return f->alpha;
}

/// A window [t_start, t_end] without a single exit: clogged if the run ended arrested (nothing
/// ever passed and the bed came to rest), otherwise undecided (the flow may just not have started).
/// t_c was checked by the caller.
ClogStats noExits(const ClogStatsOptions& o) {
  if (!std::isfinite(*o.t_start_s) || !std::isfinite(*o.t_end_s) || *o.t_end_s < *o.t_start_s)
    throw InputError("the window [t_start_s, t_end_s] = [" + num(*o.t_start_s) + ", " + num(*o.t_end_s) +
                     "] must be finite with t_end_s >= t_start_s");
  ClogStats r;
  r.t_start_s = *o.t_start_s;
  r.t_end_s = *o.t_end_s;
  r.lead_in_s = r.t_end_s - r.t_start_s;  // the first exit never came
  r.arrested = o.arrested;
  r.t_c_automatic = !o.t_c_s;
  r.t_c_s = o.t_c_s;
  r.state = o.arrested ? FlowState::Clogged : FlowState::Undecided;
  r.state_certain = o.arrested;
  return r;
}

}  // namespace

std::string toString(FlowState s) {
  switch (s) {
    case FlowState::Continuous:
      return "continuous";
    case FlowState::Intermittent:
      return "intermittent";
    case FlowState::Clogged:
      return "clogged";
    case FlowState::Undecided:
      return "undecided";
  }
  return "undecided";
}

std::optional<PowerLawFit> fitPowerLawTail(const std::vector<double>& durations_s,
                                           const std::vector<double>& censored_s, int min_tail) {
  if (min_tail < 2) throw InputError("min_tail must be >= 2 (got " + std::to_string(min_tail) + ")");
  checkDurations(durations_s, "durations");
  checkDurations(censored_s, "censored");
  std::vector<double> u = durations_s, c = censored_s;
  std::sort(u.begin(), u.end());
  std::sort(c.begin(), c.end());
  return fitSorted(u, c, min_tail);
}

std::optional<PowerLawFit> fitPowerLawTail(const std::vector<double>& durations_s, std::optional<double> censored_s,
                                           int min_tail) {
  std::vector<double> c;
  if (censored_s) c.push_back(*censored_s);
  return fitPowerLawTail(durations_s, c, min_tail);
}

std::optional<double> automaticClogThreshold(const std::vector<double>& t) {
  std::vector<double> g;
  for (std::size_t i = 0; i + 1 < t.size(); ++i)
    if (t[i + 1] - t[i] > 0) g.push_back(t[i + 1] - t[i]);
  if (g.empty()) return std::nullopt;
  sortPositive(g);
  const std::size_t m = g.size();
  const double median = m % 2 ? g[m / 2] : 0.5 * (g[m / 2 - 1] + g[m / 2]);
  const double factor = std::max(10.0, std::log2(static_cast<double>(m) / 0.01));
  const double floor = factor * median;
  // Otsu on ln g: prefix sums give each class's weight and mean in O(1) per split.
  std::vector<double> prefix(m + 1, 0.0);
  for (std::size_t i = 0; i < m; ++i) prefix[i + 1] = prefix[i] + std::log(g[i]);
  const double total = prefix[m];
  double best = -1;
  std::optional<double> t_c;
  for (std::size_t j = 0; j + 1 < m; ++j) {  // lower class g[0..j], upper g[j+1..]
    if (!(g[j] < g[j + 1]) || g[j + 1] < floor) continue;
    const double n0 = static_cast<double>(j + 1), n1 = static_cast<double>(m - j - 1);
    const double mu0 = prefix[j + 1] / n0, mu1 = (total - prefix[j + 1]) / n1;
    const double between = n0 * n1 * (mu0 - mu1) * (mu0 - mu1);  // x m^2, same argmax
    if (between > best) {
      best = between;
      t_c = std::sqrt(g[j] * g[j + 1]);
    }
  }
  return t_c ? t_c : std::optional<double>(floor);
}

TailFit fitTailWithBootstrap(std::vector<double> u, std::vector<double> c, int min_tail, int bootstrap,
                             std::uint64_t seed, int threads) {
  if (min_tail < 2) throw InputError("min_tail must be >= 2 (got " + std::to_string(min_tail) + ")");
  for (const auto* v : {&u, &c})
    for (double d : *v)
      if (!std::isfinite(d) || d <= 0)
        throw InputError("clog durations must be finite and > 0 (got " + std::to_string(d) + ")");
  std::sort(u.begin(), u.end());
  std::sort(c.begin(), c.end());
  TailFit t;
  const TailSample sample = TailSample::fromSorted(u, c);
  t.fit = fitTail(sample, min_tail);
  if (!t.fit || bootstrap <= 0) return t;
  // Case resampling of all clogs with their censoring flag (Efron 1981), the whole fit (x_min
  // included) redone on each resample. A resample is counts over the sample's distinct values:
  // the multiset the draws make, already in order.
  const std::size_t n_clogs = u.size() + c.size();
  std::vector<std::size_t> value_of(n_clogs);  // draw index -> distinct value
  for (std::size_t k = 0; k < n_clogs; ++k) {
    const double tau = k < u.size() ? u[k] : c[k - u.size()];
    value_of[k] = static_cast<std::size_t>(std::lower_bound(sample.tau_s.begin(), sample.tau_s.end(), tau) -
                                           sample.tau_s.begin());
  }
  // Resamples in batches, one per thread: drawn here in order from the one stream, then fitted
  // side by side, so that the alphas are the same on any number of threads.
  Rng rng(seed);
  std::vector<double> alphas;
  alphas.reserve(static_cast<std::size_t>(bootstrap));
  FitBatches batches(threads, bootstrap);
  std::vector<std::vector<std::uint32_t>> complete(batches.slots()), censored(batches.slots());
  std::vector<std::optional<double>> alpha(batches.slots());
  for (int b = 0; b < bootstrap; b += batches.slots()) {
    const auto n = static_cast<std::size_t>(std::min(batches.slots(), bootstrap - b));
    for (std::size_t k = 0; k < n; ++k) {
      complete[k].assign(sample.tau_s.size(), 0u);
      censored[k].assign(sample.tau_s.size(), 0u);
      for (std::size_t draw = 0; draw < n_clogs; ++draw) {
        const std::size_t idx = drawIndex(rng, n_clogs);
        ++(idx < u.size() ? complete[k] : censored[k])[value_of[idx]];
      }
    }
    batches.run(n, [&](std::size_t k) {
      const auto f = fitTail(sample.withCounts(complete[k], censored[k]), min_tail);
      alpha[k] = f ? std::optional<double>(f->alpha) : std::nullopt;
    });
    for (std::size_t k = 0; k < n; ++k)
      if (alpha[k]) alphas.push_back(*alpha[k]);
  }
  t.bootstrap_fitted = static_cast<int>(alphas.size());
  // A CI from a minority of resamples would describe only the lucky ones: require half.
  if (2 * alphas.size() >= static_cast<std::size_t>(bootstrap)) {
    std::sort(alphas.begin(), alphas.end());
    t.alpha_ci = std::array<double, 2>{quantile(alphas, 0.025), quantile(alphas, 0.975)};
    const auto above = std::count_if(alphas.begin(), alphas.end(), [](double a) { return a > 1; });
    t.p_alpha_gt_1 = static_cast<double>(above) / static_cast<double>(alphas.size());
  }
  return t;
}

namespace {

/// The exit times (finite, >= 0, non-decreasing) and t_c; checked before a window without exits
/// is answered, as both apply to it.
void checkExitTimesAndThreshold(const std::vector<double>& t, const ClogStatsOptions& o) {
  if (t.empty() && !(o.t_start_s && o.t_end_s))
    throw InputError("exit_times is empty: no exit to analyse (a window without exits needs t_start_s and t_end_s)");
  for (std::size_t i = 0; i < t.size(); ++i) {
    const bool bad = !std::isfinite(t[i]) || t[i] < 0 || (i > 0 && t[i] < t[i - 1]);
    if (!bad) continue;  // the message is built only for the bad value: formatting each costs more than the fit
    const std::string at = "exit_times[" + std::to_string(i) + "] = " + num(t[i]);
    if (!std::isfinite(t[i])) throw InputError(at + " is not a finite number");
    if (t[i] < 0) throw InputError(at + " is negative");
    throw InputError(at + " is before exit_times[" + std::to_string(i - 1) + "] = " + num(t[i - 1]) +
                     " (exit times must be non-decreasing)");
  }
  if (o.t_c_s && (!std::isfinite(*o.t_c_s) || !(*o.t_c_s > 0)))
    throw InputError("t_c_s (the clog threshold t_c) must be finite and > 0 (got " + num(*o.t_c_s) + ")");
}

/// The window against the (non-empty) exits, and the fit's options.
void checkWindowAndFitOptions(const std::vector<double>& t, const ClogStatsOptions& o) {
  if (o.t_start_s && (!std::isfinite(*o.t_start_s) || *o.t_start_s > t.front()))
    throw InputError("t_start_s = " + num(*o.t_start_s) + " must be finite and <= the first exit (" + num(t.front()) +
                     ")");
  if (o.t_end_s && (!std::isfinite(*o.t_end_s) || *o.t_end_s < t.back()))
    throw InputError("t_end_s = " + num(*o.t_end_s) + " must be finite and >= the last exit (" + num(t.back()) + ")");
  if (o.min_tail < 2) throw InputError("min_tail must be >= 2 (got " + std::to_string(o.min_tail) + ")");
  if (o.bootstrap < 0) throw InputError("bootstrap must be >= 0 (got " + std::to_string(o.bootstrap) + ")");
  if (o.gof_sets < 0) throw InputError("gof_sets must be >= 0 (got " + std::to_string(o.gof_sets) + ")");
  if (o.threads < 1) throw InputError("threads must be >= 1 (got " + std::to_string(o.threads) + ")");
}

/// The clogs tau and avalanches s of the segmentation, with their means <tau> and <s>.
void recordClogsAndAvalanches(const Segmentation& s, ClogStats& r) {
  r.clog_durations_s = s.clogs;
  r.censored_clog_s = s.censored;
  r.avalanche_sizes = s.avalanches;
  r.first_avalanche_size = s.first;
  r.last_avalanche_size = s.last;
  if (!s.clogs.empty()) {
    double sum = 0;
    for (double d : s.clogs) sum += d;
    r.mean_clog_s = sum / static_cast<double>(s.clogs.size());
  }
  if (!s.avalanches.empty()) {
    double sum = 0;
    for (std::size_t a : s.avalanches) sum += static_cast<double>(a);
    r.mean_avalanche_size = sum / static_cast<double>(s.avalanches.size());
  }
}

/// CSN 2009 sec. 4.1: synthetic sets of the same size, drawn from the fitted power law above
/// x_min with the observed tail share, from the observed values below it otherwise; each
/// refitted (x_min included); p = share with a KS distance >= the observed one. nullopt when no
/// synthetic set could be fitted. u, c: the sorted uncensored and censored clogs fitted.
/// Approximation: the synthetic sets are uncensored (how the censoring time arises is not
/// modelled); with one censored clog among >= min_tail this moves p little.
std::optional<double> gofPValue(const PowerLawFit& f, const std::vector<double>& u, const std::vector<double>& c,
                                const ClogStatsOptions& o) {
  std::vector<double> body;
  for (double d : u)
    if (d < f.x_min_s) body.push_back(d);
  const std::size_t n = u.size() + c.size();
  const auto in_tail = static_cast<std::size_t>(f.n_tail) +
                       static_cast<std::size_t>(c.end() - std::lower_bound(c.begin(), c.end(), f.x_min_s));
  const double tail_share = body.empty() ? 1.0 : static_cast<double>(in_tail) / static_cast<double>(n);
  Rng rng(o.seed ^ 0x5851f42d4c957f2dULL);    // its own stream: changing `bootstrap` leaves p alone
  FitBatches batches(o.threads, o.gof_sets);  // drawn here in order, sorted and fitted side by side
  std::vector<std::vector<double>> syn(batches.slots(), std::vector<double>(n));
  std::vector<std::optional<double>> ks(batches.slots());
  const std::vector<double> none;
  int fitted = 0, worse = 0;
  for (int set = 0; set < o.gof_sets; set += batches.slots()) {
    const auto sets = static_cast<std::size_t>(std::min(batches.slots(), o.gof_sets - set));
    for (std::size_t k = 0; k < sets; ++k)
      for (double& x : syn[k]) {
        if (rng.uniform() < tail_share) x = f.x_min_s * std::pow(1.0 - rng.uniform(), -1.0 / f.alpha);
        else x = body[drawIndex(rng, body.size())];
      }
    batches.run(sets, [&](std::size_t k) {
      sortPositive(syn[k]);
      const auto g = fitSorted(syn[k], none, o.min_tail);
      ks[k] = g ? std::optional<double>(g->ks_distance) : std::nullopt;
    });
    for (std::size_t k = 0; k < sets; ++k)
      if (ks[k]) ++fitted, worse += *ks[k] >= f.ks_distance ? 1 : 0;
  }
  if (fitted == 0) return std::nullopt;
  return static_cast<double>(worse) / static_cast<double>(fitted);
}

/// The flow state from the arrest, the clogs and alpha, and whether the CI of alpha settles it.
void decideFlowState(const Segmentation& s, bool arrested, ClogStats& r) {
  if (arrested) {
    r.state = FlowState::Clogged;
    r.state_certain = true;
  } else if (!r.t_c_s) {
    // No threshold (automatic, and no positive gap): no clog can be told from a flowing gap.
    r.state = FlowState::Undecided;
    r.state_certain = false;
  } else if (s.clogs.empty() && !s.censored) {
    r.state = FlowState::Continuous;
    r.state_certain = true;
  } else if (!r.fit) {
    r.state = FlowState::Undecided;
    r.state_certain = false;
  } else if (r.fit->alpha <= 1) {
    r.state = FlowState::Clogged;
    r.state_certain = r.alpha_ci && (*r.alpha_ci)[1] <= 1;
  } else {
    r.state = FlowState::Intermittent;
    r.state_certain = r.alpha_ci && (*r.alpha_ci)[0] > 1;
  }
}

}  // namespace

ClogStats analyseExits(const std::vector<double>& t, const ClogStatsOptions& o) {
  checkExitTimesAndThreshold(t, o);
  if (t.empty()) return noExits(o);
  checkWindowAndFitOptions(t, o);

  ClogStats r;
  r.n_exits = t.size();
  r.t_start_s = o.t_start_s.value_or(t.front());
  r.t_end_s = o.t_end_s.value_or(t.back());
  r.lead_in_s = t.front() - r.t_start_s;
  r.arrested = o.arrested;
  r.t_c_automatic = !o.t_c_s;
  r.t_c_s = o.t_c_s ? o.t_c_s : automaticClogThreshold(t);

  const Segmentation s = segment(t, r.t_end_s, r.t_c_s, o.arrested);
  recordClogsAndAvalanches(s, r);

  // The tail fit. An arrest recorded with t_end at the last exit has a censored length 0: it
  // says nothing about the tail and is left out of the fit (the state is clogged anyway).
  std::vector<double> u = s.clogs, c;
  std::sort(u.begin(), u.end());
  if (s.censored && *s.censored > 0) c.push_back(*s.censored);
  {
    TailFit tail = fitTailWithBootstrap(u, c, o.min_tail, o.bootstrap, o.seed, o.threads);
    r.fit = tail.fit;
    r.alpha_ci = tail.alpha_ci;
    r.p_alpha_gt_1 = tail.p_alpha_gt_1;
    r.bootstrap_fitted = tail.bootstrap_fitted;
  }
  if (r.fit && o.gof_sets > 0) r.gof_p_value = gofPValue(*r.fit, u, c, o);

  // alpha with t_c halved and doubled: whether the choice of t_c matters.
  if (r.t_c_s) {
    r.alpha_at_half_t_c = alphaAt(t, r.t_end_s, 0.5 * *r.t_c_s, o.arrested, o.min_tail);
    r.alpha_at_double_t_c = alphaAt(t, r.t_end_s, 2.0 * *r.t_c_s, o.arrested, o.min_tail);
  }

  decideFlowState(s, o.arrested, r);
  return r;
}

nlohmann::ordered_json toJson(const ClogStats& r) {
  using J = nlohmann::ordered_json;
  auto opt = [](const std::optional<double>& v) { return v ? J(*v) : J(nullptr); };
  J j;
  j["n_exits"] = r.n_exits;
  j["n_clogs"] = r.nClogs();
  j["t_start_s"] = r.t_start_s;
  j["t_end_s"] = r.t_end_s;
  j["lead_in_s"] = r.lead_in_s;
  j["t_c_s"] = opt(r.t_c_s);
  j["t_c_automatic"] = r.t_c_automatic;
  j["arrested"] = r.arrested;
  j["clog_durations_s"] = r.clog_durations_s;
  j["censored_clog_s"] = opt(r.censored_clog_s);
  j["mean_clog_s"] = opt(r.mean_clog_s);
  j["avalanche_sizes"] = r.avalanche_sizes;
  j["first_avalanche_size"] = r.first_avalanche_size;
  j["last_avalanche_size"] = r.last_avalanche_size;
  j["mean_avalanche_size"] = opt(r.mean_avalanche_size);
  j["alpha"] = r.fit ? J(r.fit->alpha) : J(nullptr);
  j["alpha_ci"] = r.alpha_ci ? J::array({(*r.alpha_ci)[0], (*r.alpha_ci)[1]}) : J(nullptr);
  j["p_alpha_gt_1"] = opt(r.p_alpha_gt_1);
  j["bootstrap_fitted"] = r.bootstrap_fitted;
  j["x_min_s"] = r.fit ? J(r.fit->x_min_s) : J(nullptr);
  j["n_tail"] = r.fit ? J(r.fit->n_tail) : J(nullptr);
  j["censored_in_tail"] = r.fit ? J(r.fit->censored_in_tail) : J(nullptr);
  j["ks_distance"] = r.fit ? J(r.fit->ks_distance) : J(nullptr);
  j["gof_p_value"] = opt(r.gof_p_value);
  j["alpha_at_half_t_c"] = opt(r.alpha_at_half_t_c);
  j["alpha_at_double_t_c"] = opt(r.alpha_at_double_t_c);
  j["state"] = toString(r.state);
  j["state_certain"] = r.state_certain;
  return j;
}

}  // namespace poreflow::engine::experiment
