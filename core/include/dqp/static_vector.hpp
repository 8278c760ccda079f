#pragma once
// A vector with a compile-time capacity and in-place storage: the core's only
// container. push_back reports overflow instead of allocating.
#include <cstddef>

namespace dqp {

template <typename T, std::size_t N>
class StaticVector {
 public:
  static constexpr std::size_t kCapacity = N;

  // False, changing nothing, when full: every caller says what a full vector
  // means for it (a Status, or (void) where the capacity was checked before).
  [[nodiscard]] bool push_back(const T& value) {
    if (size_ >= N) return false;
    data_[size_++] = value;
    return true;
  }
  // A copy of another vector of the same capacity (its elements only, not the
  // whole storage): it always fits.
  void assign(const StaticVector& other) {
    for (std::size_t i = 0; i < other.size_; ++i) data_[i] = other.data_[i];
    size_ = other.size_;
  }
  void pop_back() { if (size_ > 0) --size_; }
  void clear() { size_ = 0; }
  [[nodiscard]] bool resize(std::size_t n) {
    if (n > N) return false;
    size_ = n;
    return true;
  }
  // Inserts before position pos; false when full.
  [[nodiscard]] bool insert(std::size_t pos, const T& value) {
    if (size_ >= N || pos > size_) return false;
    for (std::size_t i = size_; i > pos; --i) data_[i] = data_[i - 1];
    data_[pos] = value;
    ++size_;
    return true;
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == N; }
  static constexpr std::size_t capacity() { return N; }

  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  T& front() { return data_[0]; }
  const T& front() const { return data_[0]; }
  T& back() { return data_[size_ - 1]; }
  const T& back() const { return data_[size_ - 1]; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  T* data() { return data_; }
  const T* data() const { return data_; }

 private:
  T data_[N]{};
  std::size_t size_ = 0;
};

}  // namespace dqp
