// Validation, opt-in (ctest -L long): the packing fraction of poured beds (PouredBed.hpp) over 4
// insertion seeds, with and without rolling resistance: the source of test_packing.cpp's bands.
// Each mean lies in its band, and the means differ by more than 4 standard errors of their
// difference (the measured means: docs/validation.md).
#include "PouredBed.hpp"

using namespace poreflow::validation;

TEST(PackingLong, SeveralSeedsWithAndWithoutRollingResistance) {
  std::pair<double, double> resisting, free;  // mean, squared standard error
  for (const double mu_r : {0.3, 0.0}) {
    std::vector<double> phi;
    for (std::uint64_t seed = 1; seed <= 4; ++seed) phi.push_back(pour(mu_r, seed).phi);
    double mean = 0, var = 0;
    const double n = static_cast<double>(phi.size());
    for (const double f : phi) mean += f / n;
    for (const double f : phi) var += (f - mean) * (f - mean) / (n - 1);
    std::printf("mu_r %.1f: phi %.4f %.4f %.4f %.4f, mean %.4f, sd %.4f\n", mu_r, phi[0], phi[1], phi[2], phi[3], mean,
                std::sqrt(var));
    (mu_r > 0 ? resisting : free) = {mean, var / n};
  }
  EXPECT_GT(resisting.first, 0.559);
  EXPECT_LT(resisting.first, 0.584);
  EXPECT_GT(free.first, 0.588);
  EXPECT_LT(free.first, 0.607);
  EXPECT_GT(free.first - resisting.first, 4 * std::sqrt(free.second + resisting.second));
}
