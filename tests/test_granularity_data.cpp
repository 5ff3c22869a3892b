// Granularity on real meshes: glTF assets made of many separate pieces (BrainStem.glb comes
// out in hundreds of parts, 2CylinderEngine.glb in over a hundred) and PSB models. Exact
// counts, nested cuts, max_parts across pieces that do not touch, min_parts above what the
// threshold leaves, and labels_at equal to a run asking for the count.
#include <cefm/cefm.h>
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <vector>

#include "test_data.h"

namespace cefm {
namespace {

int32_t count_parts(const std::vector<int32_t>& labels) {
  return static_cast<int32_t>(std::set<int32_t>(labels.begin(), labels.end()).size());
}

bool nested(const std::vector<int32_t>& fine, const std::vector<int32_t>& coarse) {
  std::map<int32_t, int32_t> into;
  for (size_t f = 0; f < fine.size(); ++f) {
    const auto [it, inserted] = into.emplace(fine[f], coarse[f]);
    if (!inserted && it->second != coarse[f]) return false;
  }
  return true;
}

Params with(int parts, int min_parts, int max_parts) {
  Params p;
  p.merge.parts = parts;
  p.merge.min_parts = min_parts;
  p.merge.max_parts = max_parts;
  return p;
}

TEST(GranularityData, EngineEveryCutIsExactAndNested) {
  CEFM_REQUIRE_DATA("gltf/2CylinderEngine.glb");
  const Mesh mesh = read_mesh(test::data_path("gltf/2CylinderEngine.glb").string());
  const Segmentation plain = segment(mesh);
  ASSERT_GT(plain.num_parts, 50);
  ASSERT_EQ(static_cast<int32_t>(plain.merges.size()), plain.premerge_parts - 1);
  std::vector<int32_t> finer = labels_at(plain, plain.premerge_parts);
  for (int32_t k : {plain.premerge_parts, plain.num_parts, 100, 50, 20, 10, 5, 2, 1}) {
    const std::vector<int32_t> cut = labels_at(plain, k);
    EXPECT_EQ(count_parts(cut), k);
    EXPECT_TRUE(nested(finer, cut)) << k;
    finer = cut;
  }
  for (int32_t k : {10, 1}) {
    const Segmentation s = segment(mesh, with(k, 0, 0));
    EXPECT_EQ(s.num_parts, k);
    EXPECT_EQ(s.labels, labels_at(plain, k)) << k;
  }
}

TEST(GranularityData, BrainStemMaxPartsJoinsPiecesThatDoNotTouch) {
  CEFM_REQUIRE_DATA("gltf/BrainStem.glb");
  const Mesh mesh = read_mesh(test::data_path("gltf/BrainStem.glb").string());
  const Segmentation s = segment(mesh, with(0, 0, 20));
  EXPECT_LE(s.num_parts, 20);
  EXPECT_EQ(s.num_parts, 20);  // it has far more than 20 before the merge
  int proximity = 0;
  for (const Merge& m : s.merges) proximity += m.kind == Merge::Kind::kProximity;
  EXPECT_GT(proximity, 0);
  const Segmentation one = segment(mesh, with(0, 0, 1));
  EXPECT_EQ(one.num_parts, 1);
}

TEST(GranularityData, PsbMinPartsUndoesTheLastMerges) {
  CEFM_REQUIRE_DATA("psb/off/341.off");
  const Mesh mesh = read_mesh(test::data_path("psb/off/341.off").string());
  const Segmentation plain = segment(mesh);
  const int32_t more = plain.num_parts + 2;
  ASSERT_GE(plain.premerge_parts, more);
  const Segmentation s = segment(mesh, with(0, more, 0));
  EXPECT_EQ(s.num_parts, more);
  EXPECT_TRUE(nested(s.labels, plain.labels));
  // Already at least as many: unchanged.
  EXPECT_EQ(segment(mesh, with(0, plain.num_parts, 0)).labels, plain.labels);
}

}  // namespace
}  // namespace cefm
