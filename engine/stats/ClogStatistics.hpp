#pragma once
/// @file ClogStatistics.hpp
/// Clog statistics of an outlet's exit times (docs/experiment.md, "Clog statistics"; paper
/// section III, Fig. 2): clogs and avalanches, the power-law tail exponent alpha of the clog
/// lifetimes, P(T > tau) ~ tau^-alpha, with its bootstrap confidence interval, and the flow state.
/// One implementation, used by the experiment run and by `poreflow clogstats`.
///
/// Definitions (t_i the exit times, window [t_start, t_end]):
/// - gap g_i = t_{i+1} - t_i; a gap > t_c is a clog of lifetime tau = g_i.
/// - lead-in t_0 - t_start: not a clog (the window may open before the flow starts).
/// - censored clog: t_end - t_last > t_c (or the run ended arrested): a clog still open at the end,
///   lifetime known only to exceed t_end - t_last (right-censored).
/// - avalanche: the exits between two consecutive clogs. The first (from the window start to the
///   first clog) and the last (from the last clog to the window end, when no censored clog closes
///   it) are cut by the window and reported apart. Invariant:
///   n_exits == sum(avalanche_sizes) + first_avalanche_size + last_avalanche_size.
/// - state: see FlowState.
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace poreflow::engine::experiment {

/// Options of analyseExits(). All times in seconds.
struct ClogStatsOptions {
  /// Clog threshold t_c [s] (> 0, finite). Unset: chosen from the gaps (automaticClogThreshold()).
  std::optional<double> t_c_s;
  /// Measuring window [s]. Unset: the first / last exit. t_start <= first exit, t_end >= last.
  std::optional<double> t_start_s, t_end_s;
  /// The run ended in permanent arrest: the time after the last exit is a clog (censored), and
  /// the state is "clogged" whatever alpha says (an observed arrest outranks a fitted exponent).
  bool arrested = false;
  /// Fewest uncensored clogs >= x_min for a fit (>= 2). 10: below it the MLE's relative standard
  /// error alpha/sqrt(k) exceeds ~30% and the KS choice of x_min is noise. The state needs a fit,
  /// so this is also the fewest clogs for a state other than continuous/clogged-by-arrest
  /// ("undecided" below it); a separate min_clogs_for_state would allow a state from a fit we
  /// refuse to make, so there is none.
  int min_tail = 10;
  /// Bootstrap resamples for the CI of alpha (>= 0; 0: no CI). 1000: the 2.5/97.5% quantiles
  /// then rest on 25 resamples each side, enough for a CI quoted to two digits.
  int bootstrap = 1000;
  /// Synthetic sets for the goodness-of-fit p-value (Clauset, Shalizi & Newman 2009, sec. 4.1;
  /// >= 0; 0: no p-value). 200 gives p to about +-0.03 (CSN's 2500 for +-0.01 costs 12x more);
  /// enough to tell "plausible" (p > 0.1) from "ruled out".
  int gof_sets = 200;
  /// Seed of the resampling (xoshiro256**, engine/core/Rng.hpp): fixed by default so that the same input
  /// gives the same output on every machine.
  std::uint64_t seed = 20091130;
  /// Threads for the bootstrap and goodness-of-fit refits (>= 1). The resamples are drawn in
  /// order from one stream whatever the count, so the results do not depend on it.
  int threads = 1;
};

/// A power-law tail fit P(T > tau) = (tau / x_min)^-alpha for tau >= x_min.
struct PowerLawFit {
  /// alpha = (k - 1) / sum_{tail} ln(tau_i / x_min): k uncensored tail clogs, the sum over every
  /// tail clog including censored ones (their survival term (tau_c / x_min)^-alpha in the
  /// likelihood). Why k - 1 and not CSN's k: x_min is itself one of the tail points and carries no
  /// information (ln 1 = 0); given x_min, the k - 1 points above it are Pareto, and (k - 1) / S is
  /// their MLE. It also removes most of the small-sample bias of k / S (E[k/S] = alpha k/(k-2)).
  double alpha = 0;
  double x_min_s = 0;             ///< chosen among the distinct uncensored durations, by min KS distance
  double ks_distance = 0;         ///< sup |S_KM(tau) - (tau/x_min)^-alpha| over the tail (S_KM: Kaplan-Meier)
  int n_tail = 0;                 ///< k: uncensored clogs >= x_min
  bool censored_in_tail = false;  ///< a censored clog >= x_min entered the fit
};

/// The flow state (docs/experiment.md, "Clog statistics"; paper Fig. 2(c)).
enum class FlowState {
  Continuous,    ///< no clog in the window and not arrested
  Intermittent,  ///< alpha > 1: <tau> is finite, the flow always resumes
  Clogged,       ///< alpha <= 1 (<tau> diverges), or the run ended arrested
  /// clogs seen but too few for a fit (n_tail < min_tail or no x_min); or nothing to tell clogs
  /// by: no exit in the window, or no threshold (automatic t_c with no positive gap)
  Undecided,
};
inline constexpr FlowState kFlowStates[] = {FlowState::Clogged, FlowState::Intermittent, FlowState::Continuous,
                                            FlowState::Undecided};
std::string toString(FlowState s);

/// Everything analyseExits() measures. Times in seconds; "null" in JSON = std::nullopt.
struct ClogStats {
  std::size_t n_exits = 0;
  double t_start_s = 0, t_end_s = 0;
  double lead_in_s = 0;         ///< first exit - t_start
  std::optional<double> t_c_s;  ///< threshold used; unset only if automatic with no positive gap
  bool t_c_automatic = false;
  std::vector<double> clog_durations_s;   ///< complete clogs, in time order (n_clogs = size)
  std::optional<double> censored_clog_s;  ///< clog open at the end (its length so far), or unset
  bool arrested = false;
  std::vector<std::size_t> avalanche_sizes;       ///< complete avalanches, between two clogs
  std::size_t first_avalanche_size = 0;           ///< cut by the window start (all exits if no clog)
  std::size_t last_avalanche_size = 0;            ///< cut by the window end (0 if a clog is open there)
  std::optional<double> mean_clog_s;              ///< <tau> over complete clogs (censored one excluded:
                                                  ///< only a lower bound of its length is known)
  std::optional<double> mean_avalanche_size;      ///< <s> over complete avalanches
  std::optional<PowerLawFit> fit;                 ///< the tail fit of all clogs (censored one included)
  std::optional<std::array<double, 2>> alpha_ci;  ///< 95% percentile bootstrap CI of alpha
  std::optional<double> p_alpha_gt_1;             ///< share of bootstrap alphas > 1
  int bootstrap_fitted = 0;                       ///< resamples on which the fit succeeded
  std::optional<double> gof_p_value;              ///< CSN semi-parametric bootstrap p of ks_distance
  /// alpha with the threshold halved / doubled (same window and censoring rule), so a reader sees
  /// whether t_c matters. Computed for automatic and given t_c alike.
  std::optional<double> alpha_at_half_t_c, alpha_at_double_t_c;
  FlowState state = FlowState::Undecided;
  /// The state is not in doubt: continuous or arrested (observed, not fitted), or the whole CI of
  /// alpha on the state's side of 1 (clogged: upper end <= 1; intermittent: lower end > 1);
  /// false for a fitted state without a CI (bootstrap 0, or under half the resamples fitted).
  bool state_certain = false;

  std::size_t nClogs() const { return clog_durations_s.size(); }
};

/// Analyses exit times [s] (finite, >= 0, non-decreasing: equal times allowed, two particles may
/// leave in one step). An empty list is an observation only within a given window (t_start_s and
/// t_end_s both set): no exit in it, state clogged if arrested, else undecided; without a window it
/// is an error. Throws InputError naming the bad index/value or option.
/// Cost: a fit scans every x_min candidate as CSN do, at O(1) for alpha and nearly always one
/// event for the KS distance (engine/stats/PowerLawTail.hpp), so O(N) after the sort; done
/// 1 + bootstrap + gof_sets times (times measured with the defaults: docs/benchmarks.md, "The
/// clog statistics").
ClogStats analyseExits(const std::vector<double>& exit_times_s, const ClogStatsOptions& options);

/// The automatic clog threshold [s] from the positive gaps (zero gaps are flowing by definition
/// and have no logarithm). Unset when there is no positive gap.
///
/// Inter-exit times are bimodal in log: flowing gaps (~ dp / v) and blockages. Otsu's threshold on
/// ln(gap) (maximise the between-class variance w0 w1 (mu0 - mu1)^2) over the admissible splits,
/// those whose upper class starts at >= F x median gap; t_c = geometric mean of the two sorted gaps
/// bordering the split. No admissible split: t_c = F x median (and then no gap exceeds it).
/// Why the restriction: clogs are a small minority of gaps (one per avalanche), and plain Otsu
/// then prefers to cut the broad flowing mode itself (log of an exponential has sd 1.28).
/// Why F = max(10, log2(m / 0.01)) for m positive gaps: for Poisson (exponential) flow
/// P(g > F median) = 2^-F, so the chance that any of m flowing gaps is taken for a clog is
/// m 2^-F <= 1%; steady flow gives no clogs whatever its length (the largest of m exponential
/// gaps grows like log2(m) medians, so a fixed factor would not do). The floor 10: a blockage must
/// be an order of magnitude longer than a typical gap to be called one, even in short runs.
std::optional<double> automaticClogThreshold(const std::vector<double>& exit_times_s);

/// The power-law tail fit (PowerLawFit) of clog durations [s] plus at most one censored
/// duration; unset if no x_min has >= min_tail uncensored clogs at or above it with a finite alpha.
/// Throws InputError for min_tail < 2 or a non-finite / non-positive duration.
std::optional<PowerLawFit> fitPowerLawTail(const std::vector<double>& durations_s, std::optional<double> censored_s,
                                           int min_tail);
/// The same with any number of censored durations (a bootstrap resample may draw the censored
/// clog several times, or never).
std::optional<PowerLawFit> fitPowerLawTail(const std::vector<double>& durations_s,
                                           const std::vector<double>& censored_s, int min_tail);

/// The tail fit of clog durations (complete ones, and censored ones: still open when their run
/// ended) with its 95% case-resampling bootstrap CI and the share of resampled alphas > 1, as
/// analyseExits computes them; also for clogs pooled from several replicas of one point.
/// Throws InputError for min_tail < 2 or a non-finite / non-positive duration.
struct TailFit {
  std::optional<PowerLawFit> fit;
  std::optional<std::array<double, 2>> alpha_ci;
  std::optional<double> p_alpha_gt_1;
  int bootstrap_fitted = 0;
};
TailFit fitTailWithBootstrap(std::vector<double> complete_s, std::vector<double> censored_s, int min_tail,
                             int bootstrap, std::uint64_t seed, int threads = 1);
/// The stable script interface (docs/experiment.md, "Clog statistics"): n_exits, n_clogs, clog_durations_s,
/// avalanche_sizes, censored_clog_s, alpha, alpha_ci, x_min_s, n_tail, mean_avalanche_size, state,
/// t_c_s, t_c_automatic, first/last_avalanche_size, mean_clog_s, ks_distance, gof_p_value,
/// p_alpha_gt_1, state_certain, alpha_at_half_t_c, alpha_at_double_t_c, lead_in_s, ...; null where
/// a value does not exist.
nlohmann::ordered_json toJson(const ClogStats& stats);

}  // namespace poreflow::engine::experiment
