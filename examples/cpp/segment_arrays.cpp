// segment_arrays: two spheres joined by a thin cylinder, built in memory as a program that
// keeps its geometry in column-major matrices (Eigen's default) would, segmented with explicit
// options (two threads, a progress callback), then scored against the obvious three parts.
#include <cefm/cefm.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <vector>

namespace {

// A closed surface of revolution about x from x0 to x1 with radius r(t), t in [0, 1]:
// `rings` rings of `around` vertices plus two poles, triangles wound counter-clockwise seen
// from outside (outward normals, as the SDF needs).
struct Shape {
  std::vector<std::array<double, 3>> v;
  std::vector<std::array<int32_t, 3>> f;
};

void add_revolution(Shape& s, double x0, double x1, double (*radius)(double), int rings,
                    int around) {
  const double pi = std::acos(-1.0);
  const int32_t first = static_cast<int32_t>(s.v.size());
  s.v.push_back({x0, 0, 0});
  for (int i = 1; i <= rings; ++i) {
    const double t = static_cast<double>(i) / (rings + 1);
    for (int k = 0; k < around; ++k) {
      const double a = 2 * pi * k / around;
      s.v.push_back({x0 + t * (x1 - x0), radius(t) * std::cos(a), radius(t) * std::sin(a)});
    }
  }
  s.v.push_back({x1, 0, 0});
  const int32_t last = static_cast<int32_t>(s.v.size()) - 1;
  auto ring = [&](int i, int k) { return first + 1 + (i - 1) * around + (k % around); };
  for (int k = 0; k < around; ++k) s.f.push_back({first, ring(1, k + 1), ring(1, k)});
  for (int i = 1; i < rings; ++i) {
    for (int k = 0; k < around; ++k) {
      s.f.push_back({ring(i, k), ring(i + 1, k + 1), ring(i + 1, k)});
      s.f.push_back({ring(i, k), ring(i, k + 1), ring(i + 1, k + 1)});
    }
  }
  for (int k = 0; k < around; ++k) s.f.push_back({last, ring(rings, k), ring(rings, k + 1)});
}

// A dumbbell: two bulbs (half sines) and a thin neck between them, one closed surface.
double dumbbell(double t) {
  const double pi = std::acos(-1.0);
  const double left = t < 0.4 ? std::sin(pi * t / 0.4) : 0.0;
  const double right = t > 0.6 ? std::sin(pi * (t - 0.6) / 0.4) : 0.0;
  return 0.15 + 0.85 * (left + right);
}

}  // namespace

int main() {
  Shape s;
  add_revolution(s, 0.0, 6.0, dumbbell, 120, 48);
  // Column-major copies (x of every vertex, then y, then z), as Eigen::MatrixX3d stores them.
  const int64_t nv = static_cast<int64_t>(s.v.size()), nf = static_cast<int64_t>(s.f.size());
  std::vector<double> positions(static_cast<size_t>(3 * nv));
  std::vector<int64_t> triangles(static_cast<size_t>(3 * nf));
  for (size_t i = 0; i < s.v.size(); ++i) {
    for (size_t c = 0; c < 3; ++c) positions[c * s.v.size() + i] = s.v[i][c];
  }
  for (size_t i = 0; i < s.f.size(); ++i) {
    for (size_t c = 0; c < 3; ++c) triangles[c * s.f.size() + i] = s.f[i][c];
  }
  try {
    const cefm::Mesh mesh =
        cefm::Mesh::from_arrays(cefm::col_major(positions.data(), nv, 3),
                                cefm::col_major(triangles.data(), nf, 3), "dumbbell");
    cefm::SegmentOptions options;
    options.threads = 2;
    options.progress = [](const cefm::Progress& p) {
      std::cerr << "  " << p.step << " " << static_cast<int>(100 * p.fraction) << "%\n";
    };
    const cefm::Segmentation seg = cefm::segment(mesh, cefm::Params{}, options);
    // The obvious answer: left bulb, neck, right bulb, by the x of each triangle's centroid.
    std::vector<int32_t> reference(static_cast<size_t>(nf));
    for (size_t t = 0; t < s.f.size(); ++t) {
      double x = 0;
      for (int32_t v : s.f[t]) x += s.v[static_cast<size_t>(v)][0] / 3;
      reference[t] = x < 2.4 ? 0 : (x > 3.6 ? 2 : 1);
    }
    const cefm::Scores scores = cefm::evaluate(mesh, seg.triangle_labels, reference);
    std::cout << mesh.num_triangles() << " triangles, " << seg.num_parts
              << " parts, 1 - Rand index " << scores.ri << " against the three obvious parts\n";
  } catch (const cefm::Error& e) {
    std::cerr << "segment_arrays: " << e.what() << "\n";
    return cefm::exit_code(e.kind());
  }
  return 0;
}
