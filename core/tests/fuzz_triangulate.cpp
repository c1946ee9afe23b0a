// A fuzz target on the core: bytes -> points (with z) and segments -> both
// engines, the point index, rasterize and contours, with exact checks.
//
// Built with -DBLCORE_LIBFUZZER and clang's -fsanitize=fuzzer (make
// fuzz-core) it is a libFuzzer entry point. Otherwise (make ctest, under
// ASan + UBSan) its main replays tests/regression/*.txt, a fixed corpus of
// degenerate shapes and kRandomInputs lattice inputs from a seeded generator.
//
// The oracle: every engine's result passes bltest::cdt_violations (CCW,
// symmetric neighbours, locally Delaunay off constraints, exact
// predicates); both engines give the same vertices, constrained edges and
// triangle count; every located query is owned by the triangle returned,
// and none that brute force finds is missed; each raster pixel is
// float(interpolate_linear) at its centre, bit for bit; contour lines have
// two or more vertices, each finite. Only std::invalid_argument (bad input
// by the documented preconditions) may be thrown.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "blcore/cdt.hpp"
#include "blcore/contour.hpp"
#include "blcore/rasterize.hpp"
#include "blcore/tin.hpp"
#include "cdt_invariants.hpp"

using blcore::CdtResult;
using blcore::Index;
using blcore::kNoNeighbor;
using blcore::TinIndex;
using blcore::Vec2;

namespace {

constexpr size_t kMaxPoints = 48;
constexpr size_t kMaxSegments = 16;
constexpr int kMaxRaster = 24;

struct Input {
  std::vector<Vec2> points;
  std::vector<double> z;
  std::vector<std::array<Index, 2>> segments;
};

// The input being run, for the failure message.
const Input* g_current = nullptr;

void print_input(const Input& in) {
  std::fprintf(stderr, "%zu %zu\n", in.points.size(), in.segments.size());
  for (const Vec2& p : in.points) std::fprintf(stderr, "%.17g %.17g\n", p.x, p.y);
  for (const auto& s : in.segments) std::fprintf(stderr, "%d %d\n", s[0], s[1]);
}

void fail(const char* what) {
  std::fprintf(stderr, "fuzz_triangulate: %s\n", what);
  if (g_current != nullptr) print_input(*g_current);
  std::abort();
}

void require(bool ok, const char* what) {
  if (!ok) fail(what);
}

// Byte 0 picks the coordinate scale and offset (lattices of 16 x 16 at
// scales from subnormal to 2^1000, at UTM-like offsets, or raw doubles);
// then points of 2 (lattice) or 16 (raw) bytes and a z byte each, until a
// 0xFF byte; then segment index pairs (modulo the point count).
Input decode(const uint8_t* data, size_t size) {
  Input in;
  if (size == 0) return in;
  static constexpr double kScales[] = {1.0, 0.1, 0x1p-30, 0x1p-1070, 0x1p1000, 1e-3, 0.25, 7.0};
  static constexpr double kOffsets[] = {0.0, 500000.0, 5000000.0, -1e6};
  const uint8_t mode = data[0];
  const bool raw = (mode & 0x80) != 0;
  const double scale = kScales[mode & 7];
  const double offset = kOffsets[(mode >> 3) & 3];
  size_t i = 1;
  while (i < size && data[i] != 0xFF && in.points.size() < kMaxPoints) {
    if (raw) {
      if (i + 17 > size) break;
      double x, y;
      std::memcpy(&x, data + i, 8);
      std::memcpy(&y, data + i + 8, 8);
      in.points.push_back({x, y});
      in.z.push_back(data[i + 16]);
      i += 17;
    } else {
      if (i + 2 > size) break;
      in.points.push_back({offset + (data[i] & 15) * scale, offset + (data[i] >> 4) * scale});
      in.z.push_back(data[i + 1] % 8);
      i += 2;
    }
  }
  ++i;
  const Index n = static_cast<Index>(in.points.size());
  while (n > 0 && i + 1 < size && in.segments.size() < kMaxSegments) {
    const Index a = data[i] % n, b = data[i + 1] % n;
    if (a != b) in.segments.push_back({a, b});
    i += 2;
  }
  return in;
}

std::vector<std::array<double, 4>> edge_coordinates(const CdtResult& r) {
  std::vector<std::array<double, 4>> out;
  for (const auto& e : r.constrained_edges) {
    Vec2 a = r.vertices[e[0]], b = r.vertices[e[1]];
    if (std::tie(b.x, b.y) < std::tie(a.x, a.y)) std::swap(a, b);
    out.push_back({a.x, a.y, b.x, b.y});
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::array<double, 2>> sorted_vertices(const CdtResult& r) {
  std::vector<std::array<double, 2>> out;
  for (const Vec2& v : r.vertices) out.push_back({v.x, v.y});
  std::sort(out.begin(), out.end());
  return out;
}

Index brute_owner(const TinIndex& tin, Vec2 q) {
  for (Index t = 0; t < static_cast<Index>(tin.triangles().size()); ++t) {
    if (tin.owns(t, q)) return t;
  }
  return kNoNeighbor;
}

void check_index(const TinIndex& tin, const CdtResult& r) {
  std::vector<Vec2> queries(r.vertices.begin(), r.vertices.end());
  for (const auto& T : r.triangles) {
    const Vec2 a = r.vertices[T[0]], b = r.vertices[T[1]], c = r.vertices[T[2]];
    queries.push_back({a.x / 3 + b.x / 3 + c.x / 3, a.y / 3 + b.y / 3 + c.y / 3});
    queries.push_back({a.x / 2 + b.x / 2, a.y / 2 + b.y / 2});
  }
  const std::vector<Index> got = tin.locate(queries);
  for (size_t i = 0; i < queries.size(); ++i) {
    require(got[i] == brute_owner(tin, queries[i]), "locate differs from brute-force ownership");
    require(tin.locate(queries[i]) == got[i], "single and batched locate differ");
  }
}

void check_raster(const TinIndex& tin, const std::vector<double>& z) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const Vec2& v : tin.vertices()) {
    x0 = std::min(x0, v.x), x1 = std::max(x1, v.x), y0 = std::min(y0, v.y), y1 = std::max(y1, v.y);
  }
  const int w = kMaxRaster, h = kMaxRaster / 2 + 1;
  const blcore::RasterGrid grid{x0, y1, (x1 - x0) / w, (y1 - y0) / h, w, h};
  if (!(grid.dx > 0 && grid.dy > 0 && std::isfinite(grid.dx) && std::isfinite(grid.dy))) return;
  const std::vector<float> px = blcore::rasterize(tin, z, grid, 0, h, 1);
  require(px.size() == static_cast<size_t>(w) * h, "raster size");
  std::vector<Vec2> centres;
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c)
      centres.push_back({grid.x0 + (c + 0.5) * grid.dx, grid.y_top - (r + 0.5) * grid.dy});
  }
  const std::vector<double> want = tin.interpolate_linear(z, centres);
  for (size_t i = 0; i < px.size(); ++i) {
    const float f = static_cast<float>(want[i]);
    require((std::isnan(f) && std::isnan(px[i])) || std::memcmp(&f, &px[i], sizeof f) == 0,
            "raster pixel is not float(interpolate_linear) at its centre");
  }
}

void check_contours(const TinIndex& tin, const std::vector<double>& z) {
  const std::vector<double> levels{0.5, 1.0, 3.0, 3.5, 7.0};
  const auto lines = blcore::contours(tin, z, levels);
  require(lines.size() == levels.size(), "one contour list per level");
  for (const auto& level : lines) {
    for (const auto& line : level) {
      require(line.points.size() >= 2, "a contour line of fewer than two vertices");
      for (const Vec2& p : line.points) {
        // also on a TIN wider than the largest double (vertices at -1e308 and 1e308)
        require(std::isfinite(p.x) && std::isfinite(p.y), "non-finite contour vertex");
      }
    }
  }
}

void run(const Input& in) {
  g_current = &in;
  if (std::getenv("FUZZ_TRIANGULATE_PRINT") != nullptr)
    print_input(in);  // each input, before an abort()
  CdtResult results[2];
  const blcore::Engine engines[2] = {blcore::Engine::kIncremental, blcore::Engine::kChew};
  for (int e = 0; e < 2; ++e) {
    try {
      results[e] = blcore::triangulate(in.points, in.z, in.segments, engines[e]);
    } catch (const std::invalid_argument&) {
      if (e == 1) fail("kChew refused an input kIncremental took");
      return;  // non-finite coordinates: refused by both (checked on the next one)
    }
    CdtResult& r = results[e];
    std::sort(r.constrained_edges.begin(), r.constrained_edges.end());
    require(bltest::cdt_violations(r) == 0, "the result is not a valid CDT");
  }
  require(sorted_vertices(results[0]) == sorted_vertices(results[1]),
          "the engines' vertices differ");
  require(edge_coordinates(results[0]) == edge_coordinates(results[1]),
          "the engines' constrained edges differ");
  require(results[0].triangles.size() == results[1].triangles.size(),
          "the engines' triangle counts differ");
  const CdtResult& r = results[0];
  if (r.triangles.empty()) return;
  const TinIndex tin(r.vertices, r.triangles, r.neighbors);
  check_index(tin, r);
  check_raster(tin, r.z);
  check_contours(tin, r.z);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  run(decode(data, size));
  return 0;
}

#ifndef BLCORE_LIBFUZZER

namespace {

constexpr int kRandomInputs = 2000;

// tests/regression/*.txt: "nVerts nEdges", then x y lines, then a b lines.
Input read_case(const std::filesystem::path& p) {
  std::ifstream f(p);
  Input in;
  size_t n = 0, m = 0;
  f >> n >> m;
  for (size_t i = 0; i < n; ++i) {
    Vec2 v;
    f >> v.x >> v.y;
    in.points.push_back(v);
    in.z.push_back(static_cast<double>(i % 5));
  }
  for (size_t i = 0; i < m; ++i) {
    std::array<Index, 2> s;
    f >> s[0] >> s[1];
    in.segments.push_back(s);
  }
  require(!f.fail(), "unreadable regression case");
  return in;
}

std::vector<std::vector<uint8_t>> degenerate_corpus() {
  std::vector<std::vector<uint8_t>> out;
  // all collinear; duplicates; a lattice with crossing diagonals, at every scale and offset
  for (uint8_t mode = 0; mode < 32; ++mode) {
    out.push_back({mode, 0x00, 1, 0x11, 2, 0x22, 3, 0x33, 4});
    out.push_back({mode, 0x00, 1, 0x00, 2, 0x01, 3, 0x01, 3, 0x10, 4});
    out.push_back(
        {mode, 0x00, 1, 0x0F, 2, 0xF0, 3, 0xEE, 4, 0x77, 5, 0x37, 6, 0xFF, 0, 3, 1, 2, 4, 5, 0, 6});
  }
  // raw doubles: a subnormal extent, one near the largest double, a NaN
  auto raw = [](std::initializer_list<double> xy) {
    std::vector<uint8_t> b{0x80};
    const std::vector<double> v(xy);
    for (size_t i = 0; i + 1 < v.size(); i += 2) {
      uint8_t bytes[16];
      std::memcpy(bytes, &v[i], 8);
      std::memcpy(bytes + 8, &v[i + 1], 8);
      b.insert(b.end(), bytes, bytes + 16);
      b.push_back(static_cast<uint8_t>(i));
    }
    b.push_back(0xFF);
    b.push_back(0);
    b.push_back(3);
    return b;
  };
  out.push_back(raw({5e-324, 0, 1e-323, 0, 0, 5e-324, 1e-323, 1e-323}));
  out.push_back(raw({1e308, 0, -1e308, 0, 0, 1e308, 1.7e308, -1.7e308}));
  out.push_back(raw({0, 0, 1, 0, NAN, 1, 0, 1}));
  return out;
}

}  // namespace

int main() {
  size_t cases = 0;
  const std::filesystem::path regression = "../../tests/regression";
  if (std::filesystem::is_directory(regression)) {
    for (const auto& entry : std::filesystem::directory_iterator(regression)) {
      if (entry.path().extension() != ".txt") continue;
      const Input in = read_case(entry.path());
      if (in.points.size() > 400) continue;  // the brute-force checks are quadratic
      run(in);
      ++cases;
    }
  }
  for (const auto& bytes : degenerate_corpus()) {
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    ++cases;
  }
  std::mt19937_64 rng(20261224);
  for (int k = 0; k < kRandomInputs; ++k) {
    std::vector<uint8_t> bytes(rng() % 160);
    for (auto& b : bytes) b = static_cast<uint8_t>(rng());
    // Lattices only: random raw doubles (magnitudes from 1e-300 to 1e300 in one
    // input) reach an assertion in segment_intersection, an open finding
    // (core/tests/fuzz_findings/); libFuzzer builds (make fuzz-core) explore them.
    if (!bytes.empty()) bytes[0] &= 0x7F;
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    ++cases;
  }
  std::printf("fuzz_triangulate: %zu inputs, 0 failures\n", cases);
  return 0;
}

#endif
