// Handing C++ result buffers to numpy without copies: the std::vector is
// moved to the heap and owned by a capsule that numpy's array keeps alive.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <utility>
#include <vector>

namespace blpy {

namespace nb = nanobind;

template <class T>
nb::capsule owner_of(std::vector<T>* heap) {
  return nb::capsule(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
}

// A (rows, cols) numpy array that takes over `rows`' storage.
template <class Scalar, class Row>
nb::object table(std::vector<Row>&& rows, size_t cols) {
  auto* heap = new std::vector<Row>(std::move(rows));
  const size_t shape[2] = {heap->size(), cols};
  return nb::cast(nb::ndarray<nb::numpy, Scalar>(reinterpret_cast<Scalar*>(heap->data()), 2,
                                                 shape, owner_of(heap)));
}

// A (rows, cols) numpy array over a flat row-major vector of rows * cols values.
template <class Scalar>
nb::object grid(std::vector<Scalar>&& values, size_t rows, size_t cols) {
  auto* heap = new std::vector<Scalar>(std::move(values));
  const size_t shape[2] = {rows, cols};
  return nb::cast(nb::ndarray<nb::numpy, Scalar>(heap->data(), 2, shape, owner_of(heap)));
}

template <class Scalar>
nb::object column(std::vector<Scalar>&& values) {
  auto* heap = new std::vector<Scalar>(std::move(values));
  const size_t shape[1] = {heap->size()};
  return nb::cast(nb::ndarray<nb::numpy, Scalar>(heap->data(), 1, shape, owner_of(heap)));
}

}  // namespace blpy
