#pragma once
// A binary heap of entries keyed by a cell index, with each key's place in it:
// what A*'s open list and Q-learning's sweep queue both are. In-place storage
// for N keys; no allocation.
//
// `Order` says which entry comes out first: order(a, b) is true when a comes
// out before b, a strict order (order(a, a) is false; it may read its
// owner's arrays: A* orders by f and g). `KeyOf` gives an entry's key in
// [0, N). Ties come out in a fixed order for a fixed
// sequence of calls: plans stay deterministic.
//
// Cost: push, raise and pop O(log size) comparisons; clear O(size).
#include <cstddef>
#include <cstdint>

namespace dqp {

// Which of two children comes out first is often a coin toss that a branch
// predictor loses. An order that says `static constexpr bool
// kPickWithoutBranch = true` (one compare of two numbers: Q-learning's sweep
// queue) has the choice taken as a number instead. An order whose compare
// branches itself (A*'s f, then g, then the cell) keeps the branch: there the
// processor's guess lets it go on to the next level meanwhile, where a
// number would make it wait for the compare.
template <class Order>
inline constexpr bool kPicksWithoutBranch = requires { requires Order::kPickWithoutBranch; };

template <class Entry, std::size_t N, class KeyOf, class Order>
class IndexedHeap {
 public:
  explicit IndexedHeap(Order order = Order{}) : order_(order) {}

  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool contains(int key) const { return place_[key] != 0; }
  // The entry that comes out next. The heap must not be empty.
  const Entry& top() const { return heap_[0]; }
  // The entry of a key that is in the heap.
  Entry& entry_of(int key) { return heap_[place_[key] - 1]; }

  // A key not in the heap.
  void push(const Entry& e) {
    heap_[size_] = e;
    place_[KeyOf{}(e)] = size_ + 1;
    sift_up(size_++);
  }
  // The key's entry now comes out earlier than it did (changed in place or
  // through the owner's arrays): it moves up.
  void raise(int key) { sift_up(place_[key] - 1); }
  // The first entry, removed. The heap must not be empty.
  Entry pop() {
    const Entry top = heap_[0];
    place_[KeyOf{}(top)] = 0;
    const Entry last = heap_[--size_];
    if (size_ > 0) sift_down(last);
    return top;
  }
  // Empties the heap; only the keys in it are touched.
  void clear() {
    for (int i = 0; i < size_; ++i) place_[KeyOf{}(heap_[i])] = 0;
    size_ = 0;
  }

 private:
  void put(int at, const Entry& e) {
    heap_[at] = e;
    place_[KeyOf{}(e)] = at + 1;
  }
  void sift_up(int at) {
    const Entry e = heap_[at];
    while (at > 0) {
      const int parent = (at - 1) / 2;
      if (!order_(e, heap_[parent])) break;
      put(at, heap_[parent]);
      at = parent;
    }
    put(at, e);
  }
  // Places `e` from the root down (the root's entry was taken).
  void sift_down(const Entry& e) {
    int at = 0;
    for (;;) {
      int child = 2 * at + 1;
      if (child >= size_) break;
      if constexpr (kPicksWithoutBranch<Order>) {
        // Without a right child the left one is compared with itself (false:
        // the order is strict).
        const int right = child + 1 < size_ ? child + 1 : child;
        child += static_cast<int>(order_(heap_[right], heap_[child]));
      } else if (child + 1 < size_ && order_(heap_[child + 1], heap_[child])) {
        ++child;
      }
      if (!order_(heap_[child], e)) break;
      put(at, heap_[child]);
      at = child;
    }
    put(at, e);
  }

  Order order_;
  Entry heap_[N]{};
  std::int32_t place_[N]{};  // index in heap_ plus one; 0: not in the heap
  int size_ = 0;
};

}  // namespace dqp
