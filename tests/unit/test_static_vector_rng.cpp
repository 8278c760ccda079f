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

// What the size-erased Vector<T> promises: one function serves vectors of
// every capacity, each keeping to its own.
int fill_until_full(Vector<int>& v) {
  int n = 0;
  while (v.push_back(n)) ++n;
  return n;
}

TEST(StaticVector, OneFunctionServesEveryCapacityThroughVector) {
  StaticVector<int, 3> small;
  StaticVector<int, 100> large;
  EXPECT_EQ(fill_until_full(small), 3);
  EXPECT_EQ(fill_until_full(large), 100);
  EXPECT_EQ(small.capacity(), 3u);
  EXPECT_TRUE(small.full());
  // A copy into a smaller vector fails and changes nothing; into a larger one it fits.
  StaticVector<int, 200> larger;
  EXPECT_FALSE(small.assign(large));
  EXPECT_EQ(small.size(), 3u);
  EXPECT_TRUE(larger.assign(large));
  EXPECT_EQ(larger.size(), 100u);
  EXPECT_EQ(larger[99], 99);
}

TEST(StaticVector, ACopyHoldsItsOwnElements) {
  StaticVector<int, 4> a;
  ASSERT_TRUE(a.push_back(1));
  StaticVector<int, 4> b = a;
  b[0] = 7;
  ASSERT_TRUE(b.push_back(2));
  EXPECT_EQ(a[0], 1);
  EXPECT_EQ(a.size(), 1u);
  a = b;
  b[1] = 9;
  EXPECT_EQ(a.size(), 2u);
  EXPECT_EQ(a[1], 2);
  EXPECT_EQ(a.data() + 1, &a[1]);  // its own storage, not b's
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
