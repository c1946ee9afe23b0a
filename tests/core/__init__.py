"""Tests of the triangulation core through Python: breakline.triangulate and the _core kernels, and the fuzzers."""
