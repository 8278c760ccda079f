#include <gtest/gtest.h>

#include <cmath>

#include <dqp/detmath.hpp>
#include <dqp/rng.hpp>
#include <dqp/static_vector.hpp>

namespace dqp {

TEST(StaticVector, ReportsOverflowInsteadOfGrowing) {
  StaticVector<int, 3> v;
  EXPECT_TRUE(v.push_back(1));
  EXPECT_TRUE(v.push_back(2));
  EXPECT_TRUE(v.insert(1, 9));
  EXPECT_FALSE(v.push_back(4));
  EXPECT_FALSE(v.insert(0, 5));
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0], 1);
  EXPECT_EQ(v[1], 9);
  EXPECT_EQ(v[2], 2);
  EXPECT_FALSE(v.resize(4));
}

TEST(Rng, SameSeedSameSequenceOtherSeedOtherSequence) {
  Rng a(42), b(42), c(43);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next_u32();
    EXPECT_EQ(x, b.next_u32());
    differ += x != c.next_u32();
  }
  EXPECT_GT(differ, 95);
}

TEST(Rng, UniformAndBelowStayInRangeAndSpreadEvenly) {
  Rng r(7);
  int buckets[10] = {};
  for (int i = 0; i < 100000; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const auto k = r.below(10);
    ASSERT_LT(k, 10u);
    ++buckets[k];
  }
  for (int b : buckets) EXPECT_NEAR(b, 10000, 500);
}

TEST(DetMath, MatchesLibmClosely) {
  for (double x : {1e-6, 0.1, 0.5, 0.9, 1.0, 2.0, 37.5, 1e6}) {
    EXPECT_NEAR(detmath::log(x), std::log(x), 1e-12 * std::max(1.0, std::fabs(std::log(x)))) << x;
  }
  for (double y : {-300.0, -40.0, -3.3, -0.1, 0.0, 0.7, 5.0, 30.0}) {
    EXPECT_NEAR(detmath::exp(y) / std::exp(y), 1.0, 1e-12) << y;
  }
  EXPECT_NEAR(detmath::pow(0.9, 35.25), std::pow(0.9, 35.25), 1e-14);
}

}  // namespace dqp
