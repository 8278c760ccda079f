#pragma once
// Vectors with a compile-time capacity and in-place storage: the core's only
// containers. `StaticVector<T, N>` holds N elements; every interface takes
// `Vector<T>&`, the same vector with its capacity a value, so that an API does
// not name one capacity and a caller (a test, a smaller board) may pass a
// vector of any size. Overflow is reported, never allocated.
#include <cstddef>

namespace dqp {

template <typename T>
class Vector {
 public:
  Vector(const Vector&) = delete;  // a Vector is a view of a StaticVector's storage
  Vector& operator=(const Vector&) = delete;

  // False, changing nothing, when full: every caller says what a full vector
  // means for it (a Status, or (void) where the capacity was checked before).
  [[nodiscard]] bool push_back(const T& value) {
    if (size_ >= capacity_) return false;
    data_[size_++] = value;
    return true;
  }
  void pop_back() {
    if (size_ > 0) --size_;
  }
  void clear() { size_ = 0; }
  [[nodiscard]] bool resize(std::size_t n) {
    if (n > capacity_) return false;
    size_ = n;
    return true;
  }
  // Inserts before position pos; false when full.
  [[nodiscard]] bool insert(std::size_t pos, const T& value) {
    if (size_ >= capacity_ || pos > size_) return false;
    for (std::size_t i = size_; i > pos; --i) data_[i] = data_[i - 1];
    data_[pos] = value;
    ++size_;
    return true;
  }
  // A copy of `other`'s elements; false, changing nothing, when they do not fit.
  [[nodiscard]] bool assign(const Vector& other) {
    if (other.size_ > capacity_) return false;
    for (std::size_t i = 0; i < other.size_; ++i) data_[i] = other.data_[i];
    size_ = other.size_;
    return true;
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == capacity_; }
  std::size_t capacity() const { return capacity_; }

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

 protected:
  Vector(T* storage, std::size_t capacity) : data_(storage), capacity_(capacity) {}
  ~Vector() = default;

 private:
  T* data_;
  std::size_t size_ = 0;
  std::size_t capacity_;
};

template <typename T, std::size_t N>
class StaticVector : public Vector<T> {
 public:
  static constexpr std::size_t kCapacity = N;

  StaticVector() : Vector<T>(storage_, N) {}
  // Copies hold their own storage: elements are copied, the view is not.
  StaticVector(const StaticVector& other) : Vector<T>(storage_, N) { assign(other); }
  StaticVector& operator=(const StaticVector& other) {
    if (this != &other) assign(other);
    return *this;
  }
  ~StaticVector() = default;

  using Vector<T>::assign;
  // A copy of another vector of the same capacity: it always fits.
  void assign(const StaticVector& other) { (void)Vector<T>::assign(other); }

 private:
  T storage_[N]{};
};

}  // namespace dqp
