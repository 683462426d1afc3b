#pragma once
// A fixed-capacity FIFO per camera: the reference's RING_BUFFER_LEN deques (docs/method.md §4.7,
// §4.8). Pushing into a full buffer drops the oldest entry. Iteration is oldest -> newest.
#include <cstddef>
#include <deque>
#include <utility>

#include "core/error.h"

namespace tbv {

template <typename T>
class RingBuffer {
 public:
  explicit RingBuffer(std::size_t capacity = 10) : capacity_(capacity) {
    TBV_CHECK(capacity > 0, "ring buffer", "capacity must be positive");
  }
  void push(T value) {
    if (items_.size() == capacity_) items_.pop_front();
    items_.push_back(std::move(value));
  }
  std::size_t size() const { return items_.size(); }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return items_.empty(); }
  const T& operator[](std::size_t i) const { return items_[i]; }  // 0 = oldest
  auto begin() const { return items_.begin(); }
  auto end() const { return items_.end(); }

 private:
  std::size_t capacity_;
  std::deque<T> items_;
};

}  // namespace tbv
