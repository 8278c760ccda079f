#include <gtest/gtest.h>

#include <map>
#include <memory>

#include <dqp/indexed_heap.hpp>
#include <dqp/rng.hpp>

namespace dqp {

namespace {

struct Item {
  float priority;
  int key;
};
struct KeyOf {
  int operator()(const Item& item) const { return item.key; }
};
// Higher priority first, equal priorities by key: a total order, so exactly
// one entry is due at every pop. Once as it is, once with the heap's choice
// between two children taken without a branch.
struct HigherThenKey {
  bool operator()(const Item& a, const Item& b) const {
    return a.priority > b.priority || (a.priority == b.priority && a.key < b.key);
  }
};
struct HigherThenKeyPickedWithoutBranch : HigherThenKey {
  static constexpr bool kPickWithoutBranch = true;
};
static_assert(!kPicksWithoutBranch<HigherThenKey> && kPicksWithoutBranch<HigherThenKeyPickedWithoutBranch>);

constexpr int kKeys = 300;

// Random pushes, raises, pops and clears against a map of what is queued:
// every top and pop is the entry the order puts first, at every size
// (a node with one child included), and the keys' places follow.
template <class Order>
void expect_pops_in_order() {
  auto heap = std::make_unique<IndexedHeap<Item, kKeys, KeyOf, Order>>();
  std::map<int, float> queued;
  Rng rng(17);
  auto first_queued = [&] {
    Item best{queued.begin()->second, queued.begin()->first};
    for (const auto& [key, priority] : queued)
      if (HigherThenKey{}({priority, key}, best)) best = {priority, key};
    return best;
  };
  int pops = 0, raises = 0;
  for (int op = 0; op < 30000; ++op) {
    const double u = rng.uniform();
    if (u < 0.6) {
      const int key = static_cast<int>(rng.below(kKeys));
      const float priority = static_cast<float>(rng.below(40));  // many ties
      if (!heap->contains(key)) {
        heap->push({priority, key});
        queued[key] = priority;
      } else if (priority > queued[key]) {
        heap->entry_of(key).priority = priority;
        heap->raise(key);
        queued[key] = priority;
        ++raises;
      }
    } else if (u < 0.995) {
      if (queued.empty()) continue;
      const Item expected = first_queued();
      ASSERT_EQ(heap->top().key, expected.key) << op;
      const Item popped = heap->pop();
      ASSERT_EQ(popped.key, expected.key) << op;
      ASSERT_EQ(popped.priority, expected.priority) << op;
      ASSERT_FALSE(heap->contains(popped.key));
      queued.erase(popped.key);
      ++pops;
    } else {
      heap->clear();
      queued.clear();
    }
    ASSERT_EQ(heap->size(), static_cast<int>(queued.size())) << op;
  }
  EXPECT_GT(pops, 10000);
  EXPECT_GT(raises, 1000);
}

}  // namespace

TEST(IndexedHeap, EveryPopIsTheFirstInOrderThroughPushesRaisesAndClears) {
  expect_pops_in_order<HigherThenKey>();
}

TEST(IndexedHeap, EveryPopIsTheFirstInOrderWithTheChildPickedWithoutBranch) {
  expect_pops_in_order<HigherThenKeyPickedWithoutBranch>();
}

}  // namespace dqp
