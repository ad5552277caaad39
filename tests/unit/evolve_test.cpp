// Doping (Eq. 7) and environment draws.
#include <gtest/gtest.h>

#include "evolution/evolution.hpp"

namespace autogdm {
namespace {

TEST(Doping, ProbabilitiesFollowEquation7) {
  // Environment 0: medians 2, 4, 6, 8 -> D = mean of the last three = 6.
  // Environment 1: one median 3 -> D = 3. Environment 3: 1, 2 -> 1.5. Environment 2: none -> the
  // mean difficulty of the others, (6 + 3 + 1.5) / 3 = 3.5. Sum D = 6 + 3 + 3.5 + 1.5 = 14.
  std::vector<double> p = doping_probabilities({{2, 4, 6, 8}, {3}, {}, {1, 2}});
  ASSERT_EQ(p.size(), 4u);
  EXPECT_DOUBLE_EQ(p[0], 6.0 / 14);
  EXPECT_DOUBLE_EQ(p[1], 3.0 / 14);
  EXPECT_DOUBLE_EQ(p[2], 3.5 / 14);
  EXPECT_DOUBLE_EQ(p[3], 1.5 / 14);
  // No history anywhere: uniform, as without doping.
  for (double x : doping_probabilities({{}, {}, {}, {}, {}})) EXPECT_DOUBLE_EQ(x, 0.2);
}

TEST(Doping, DrawsAreDistinctAndFollowTheProbabilities) {
  Rng rng(3);
  std::vector<double> p = {0.4, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  std::vector<int> first(p.size(), 0);
  for (int k = 0; k < 20000; ++k) {
    std::vector<size_t> d = draw_environments(p, 3, rng);
    ASSERT_EQ(d.size(), 3u);
    EXPECT_NE(d[0], d[1]);
    EXPECT_NE(d[0], d[2]);
    EXPECT_NE(d[1], d[2]);
    first[d[0]]++;
  }
  EXPECT_NEAR(first[0] / 20000.0, 0.4, 0.015);  // the first draw has exactly P(i)
  EXPECT_NEAR(first[3] / 20000.0, 0.1, 0.01);
  EXPECT_EQ(draw_environments(p, 9, rng), (std::vector<size_t>{0, 1, 2, 3, 4, 5, 6}));
}

}  // namespace
}  // namespace autogdm
