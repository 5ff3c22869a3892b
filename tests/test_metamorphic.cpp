// What a segmentation must not depend on (testing/variants.h): light scan noise, a finer mesh
// of the same surface, the winding, other objects in the file, where the mesh sits and how
// big it is, the order of its faces and vertices. On analytic shapes whose parts are known
// (a shaft with a collar, a table: parts that meet at concave creases), every changed version
// is cut where the shape's parts meet; on development models, every changed version is
// labelled as the model itself.
#include <cefm/evaluate.h>
#include <cefm/segment.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "api/mesh_data.h"
#include "core/labels.h"
#include "core/tri_mesh.h"
#include "io/mesh_io.h"
#include "test_data.h"
#include "testing/shapes.h"
#include "testing/variants.h"

namespace cefm {
namespace {

struct Shape {
  const char* name;
  TriMesh mesh;
  int (*part)(const Vec3&);
};

std::vector<Shape> shapes() {
  return {{"collar", lathe(collar_profile(), 48, 0.05), &collar_part},
          {"table", lathe(table_profile(), 64, 0.04), &table_part}};
}

Segmentation segment_of(const TriMesh& m, const std::string& name) {
  return segment(detail::to_mesh(m, name));
}

TEST(Metamorphic, AnalyticShapesAreCutWhereTheirPartsMeetWhateverTheChange) {
  for (const Shape& shape : shapes()) {
    const int32_t n = shape.mesh.num_faces();
    const Segmentation clean = segment_of(shape.mesh, shape.name);
    ASSERT_LT(misplaced_area(shape.mesh, clean.labels, shape.part), 0.01) << shape.name;
    struct Change {
      const char* name;
      Variant v;
      bool same;  // labels equal to the clean mesh's, face for face
    };
    const std::vector<Change> changes = {
        {"noise", with_noise(shape.mesh, 0.001, 7), false},
        {"subdivided", subdivided(shape.mesh), false},
        {"reversed", reversed(shape.mesh), true},
        {"copies", copies(shape.mesh, 3), true},
        {"moved", moved(shape.mesh), false},
        {"shuffled", shuffled(shape.mesh, 11), false},
    };
    for (const Change& c : changes) {
      SCOPED_TRACE(std::string(shape.name) + ", " + c.name);
      const Segmentation s = segment_of(c.v.mesh, c.name);
      const std::vector<int32_t> back =
          labels_on_original(c.v, s.labels, n, /*first_only=*/std::string(c.name) == "copies");
      EXPECT_LT(misplaced_area(shape.mesh, back, shape.part), 0.01);
      if (c.same) {
        EXPECT_EQ(back, clean.labels);
      }
    }
  }
}

// The development models of several categories, each changed: the changed version's labels,
// carried back to the model, against the model's own (1 - Rand index by the benchmark's
// evaluator), and the copies' labels against each other.
TEST(Metamorphic, DevelopmentModelsAreLabelledAsThemselves) {
  CEFM_REQUIRE_DATA("psb/off");
  // Human, Cup, Chair, Table, Hand, Bearing, Vase, FourLeg.
  const std::vector<int> ids = {1, 21, 101, 141, 181, 341, 361, 381};
  std::map<std::string, double> sum;
  for (int id : ids) {
    const std::string path = test::data_path("psb/off/" + std::to_string(id) + ".off").string();
    auto loaded = io::read_mesh(path);
    ASSERT_TRUE(loaded.ok()) << path;
    const TriMesh model(loaded.value().positions, loaded.value().triangles);
    const Mesh as_read = detail::to_mesh(model, path);
    const Segmentation clean = segment(as_read);
    const int32_t n = model.num_faces();
    const std::vector<std::pair<std::string, Variant>> changes = {
        {"noise", with_noise(model, 0.001, static_cast<uint64_t>(id))},
        {"subdivided", subdivided(model)},
        {"reversed", reversed(model)},
        {"copies", copies(model, 3)},
        {"moved", moved(model)},
        {"shuffled", shuffled(model, static_cast<uint64_t>(id))},
    };
    for (const auto& [name, v] : changes) {
      const Segmentation s = segment(detail::to_mesh(v.mesh, name));
      const std::vector<int32_t> back = labels_on_original(v, s.labels, n, name == "copies");
      const double ri = evaluate(as_read, back, clean.labels).ri;
      sum[name] += ri;
      if (name == "copies") {
        EXPECT_EQ(back, clean.labels) << id << ": the first copy";
        for (int k = 1; k < 3; ++k) {
          const std::vector<int32_t> other(s.labels.begin() + k * n,
                                           s.labels.begin() + (k + 1) * n);
          EXPECT_EQ(compact_labels(other), compact_labels(back)) << id << ": copy " << k;
        }
      }
    }
  }
  // Means over the models; measured with the defaults: copies 0 (identical labels), moved
  // 0.030, shuffled 0.034 and reversed 0.036 (the SDF's cone pattern turns with a face's first
  // corner), noise 0.134, subdivided 0.080 (the model's own labels, not people's: two answers
  // people score alike can differ this much). Read at their own edges (concavity.radius 0),
  // the noisy models' labels are 0.3 from their own.
  const double m = static_cast<double>(ids.size());
  EXPECT_LT(std::abs(sum["copies"]), 1e-12);
  EXPECT_LT(sum["reversed"] / m, 0.06);
  EXPECT_LT(sum["moved"] / m, 0.05);
  EXPECT_LT(sum["shuffled"] / m, 0.06);
  EXPECT_LT(sum["noise"] / m, 0.2);
  EXPECT_LT(sum["subdivided"] / m, 0.12);
  for (const auto& [name, total] : sum) {
    std::printf("%-10s mean 1-RI against the model's own labels %.4f\n", name.c_str(), total / m);
  }
}

}  // namespace
}  // namespace cefm
