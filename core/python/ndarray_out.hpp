// Arrays across the binding boundary. Inputs: the accepted numpy layouts
// (C-contiguous, CPU), read in place as spans. Outputs: C++ result buffers
// handed to numpy without copies (the std::vector is moved to the heap and
// owned by a capsule that numpy's array keeps alive), typed by dimension so
// that the generated _core.pyi names their dtype.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <array>
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "blcore/cdt.hpp"

namespace blpy {

namespace nb = nanobind;

using PointsIn = nb::ndarray<const double, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;
using ValuesIn = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using TrianglesIn =
    nb::ndarray<const blcore::Index, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using EdgesIn = nb::ndarray<const blcore::Index, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;

template <class Scalar>
using Column = nb::ndarray<nb::numpy, Scalar, nb::ndim<1>>;
template <class Scalar>
using Table = nb::ndarray<nb::numpy, Scalar, nb::ndim<2>>;

inline std::span<const blcore::Vec2> points(const PointsIn& a) {
  return {reinterpret_cast<const blcore::Vec2*>(a.data()), a.shape(0)};
}
inline std::span<const double> values(const ValuesIn& a) { return {a.data(), a.shape(0)}; }
inline std::span<const std::array<blcore::Index, 3>> triples(const TrianglesIn& a) {
  return {reinterpret_cast<const std::array<blcore::Index, 3>*>(a.data()), a.shape(0)};
}
inline std::span<const std::array<blcore::Index, 2>> pairs(const EdgesIn& a) {
  return {reinterpret_cast<const std::array<blcore::Index, 2>*>(a.data()), a.shape(0)};
}

template <class T>
nb::capsule owner_of(std::vector<T>* heap) {
  return nb::capsule(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
}

// A (rows, cols) numpy array that takes over `rows`' storage.
template <class Scalar, class Row>
Table<Scalar> table(std::vector<Row>&& rows, size_t cols) {
  auto* heap = new std::vector<Row>(std::move(rows));
  const size_t shape[2] = {heap->size(), cols};
  return Table<Scalar>(reinterpret_cast<Scalar*>(heap->data()), 2, shape, owner_of(heap));
}

// A (rows, cols) numpy array over a flat row-major vector of rows * cols values.
template <class Scalar>
Table<Scalar> grid(std::vector<Scalar>&& values, size_t rows, size_t cols) {
  auto* heap = new std::vector<Scalar>(std::move(values));
  const size_t shape[2] = {rows, cols};
  return Table<Scalar>(heap->data(), 2, shape, owner_of(heap));
}

template <class Scalar>
Column<Scalar> column(std::vector<Scalar>&& values) {
  auto* heap = new std::vector<Scalar>(std::move(values));
  const size_t shape[1] = {heap->size()};
  return Column<Scalar>(heap->data(), 1, shape, owner_of(heap));
}

}  // namespace blpy
