// A growable byte buffer that never zero-fills: the readers and the writer resize it to the size of a
// chunk and then overwrite every byte, so std::vector's value-initialisation would be a wasted pass over
// megabytes per chunk. Internal to lib/log.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <memory>
#include <span>

namespace auvkit::log {

class Buffer {
 public:
  Buffer() = default;
  Buffer(Buffer&&) noexcept = default;
  Buffer& operator=(Buffer&&) noexcept = default;

  std::byte* data() { return data_.get(); }
  const std::byte* data() const { return data_.get(); }
  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  std::span<const std::byte> span() const { return {data_.get(), size_}; }

  void clear() { size_ = 0; }
  // Capacity at least n; keeps the contents. Grows to exactly n so that a reader's memory stays close to
  // the largest chunk it has seen rather than up to twice that.
  void reserve(size_t n) {
    if (n <= capacity_) return;
    auto grown = std::make_unique_for_overwrite<std::byte[]>(n);
    if (size_ > 0) std::memcpy(grown.get(), data_.get(), size_);
    data_ = std::move(grown);
    capacity_ = n;
  }
  // New bytes are uninitialised.
  void resize(size_t n) {
    if (n > capacity_) reserve(std::max(n, capacity_ + capacity_ / 2));
    size_ = n;
  }
  void append(const void* bytes, size_t n) {
    if (n == 0) return;
    size_t old = size_;
    resize(old + n);
    std::memcpy(data_.get() + old, bytes, n);
  }
  void append(std::span<const std::byte> bytes) { append(bytes.data(), bytes.size()); }
  // Frees the memory (after an unusually large record, so one outlier does not pin it).
  void release() {
    data_.reset();
    size_ = capacity_ = 0;
  }

 private:
  std::unique_ptr<std::byte[]> data_;
  size_t size_ = 0;
  size_t capacity_ = 0;
};

}  // namespace auvkit::log
