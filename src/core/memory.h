#pragma once
// Large arrays and the page-fault cost. On the machines scanpaint runs on, first-touching memory in 4 KiB
// pages can cost more than the work done in it (about 1 s for 400 MB on the reference VM, against 50 ms with
// 2 MiB pages). Transparent huge pages are usually enabled in "madvise" mode, so big arrays ask for them.

#include <cstddef>
#include <vector>

namespace scanpaint {

//! Asks the kernel to back the 2 MiB-aligned part of [data, data + bytes) with huge pages. Harmless when
//! unsupported; a no-op for ranges under 4 MiB.
void advise_huge_pages(const void* data, std::size_t bytes) noexcept;

//! v.resize(n, value), with huge pages requested before the new memory is first touched.
template <class T>
void resize_huge(std::vector<T>& v, std::size_t n, const T& value = T()) {
  if (n > v.capacity()) {
    std::vector<T> fresh;
    fresh.reserve(n);
    advise_huge_pages(fresh.data(), n * sizeof(T));
    fresh.insert(fresh.end(), std::make_move_iterator(v.begin()), std::make_move_iterator(v.end()));
    v.swap(fresh);
  }
  v.resize(n, value);
}

//! The bytes a vector holds reserved (its capacity, not its size): what it costs in memory.
template <class T>
std::size_t capacity_bytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

//! A vector of n copies of value whose storage asked for huge pages.
template <class T>
std::vector<T> make_huge_vector(std::size_t n, const T& value = T()) {
  std::vector<T> v;
  resize_huge(v, n, value);
  return v;
}

}  // namespace scanpaint
