// Every constant that changes cefm's output, grouped by stage of the method.
//
// Defaults are the paper's values (Zhang, Lian, Liu, Xiao, "CEFM", GRAPP 2015), or, where the
// paper is silent, the source named beside the member. Members marked "cefm's own" are
// guards or choices this project added; their defaults were chosen by PSB score.
//
// `params_to_json` and `set_param` read and write the struct by the names the command line
// uses (`--param stage.name=value`, `--print-params`): the stage's member name (`sdf`,
// `graph_cut`, ...) and the parameter's, enums as their integer values.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cefm {

// Shape diameter function (paper Sec. 3.1; Shapira, Shamir, Cohen-Or 2008).
struct SdfParams {
  // Rays per face (Shapira: 30; CGAL: 25). 25 by the quality protocol (docs/METHOD.md, mean
  // 1-RI over five ray phases): A / B 0.118 / 0.145; 20 rays 0.122 / 0.152, 16 rays 0.130 /
  // 0.153, 12 rays 0.132 / 0.144, although 12 take 21% of the instructions off PSB 224.
  int rays = 25;
  double cone_angle_deg = 120.0;    // apex angle of the ray cone (Shapira 2008, Sec. 3)
  // How ray i of n sits in the cone (half-angle h): kUniformAngle, angle h (i + 1/2) / n;
  // kTangentDisk, angle atan(tan(h) (i + 1/2) / n), CGAL's Vogel disk radii i / n shifted
  // half a step off the axis (more rays at mid angles: median ray 41 deg instead of 30).
  // Tangent disk by PSB score (dev set, CD / HD / 1-RI): 0.335 / 0.228 / 0.226, uniform angle
  // 0.360 / 0.243 / 0.232; it also follows CGAL::sdf_values closely (Pearson r >= 0.97 on
  // dev meshes where uniform angle gives 0.94-0.98, and 0.89 vs 0.56 on a thin table top).
  enum class ConeSpacing { kUniformAngle, kTangentDisk };
  ConeSpacing cone_spacing = ConeSpacing::kTangentDisk;
  // Azimuth origin of the pattern per face: kFaceVertex, the direction centroid -> the face's
  // first vertex (moves with the mesh under rigid motion, but turns when a file lists the
  // corners from another one, or the other way round); kWorldAxes, CGAL's Plane_3::base1() of
  // the inward normal (tied to the coordinate axes; for comparing with CGAL::sdf_values, whose
  // values on thin slabs depend on this phase); kFarthestCorner, the direction centroid -> the
  // corner farthest from it (ties: the first listed), which neither rigid motion nor the
  // corners' order or winding changes (cefm's own). Face vertex by PSB score over world axes
  // (0.347 / 0.232 / 0.229, CD / HD / 1-RI), and over the farthest corner by the quality
  // protocol (five-phase 1-RI A / B 0.1060 / 0.1244 against 0.1121 / 0.1265); a reversed or
  // reordered file moves the scores by less than the pattern's phase does (docs/METHOD.md).
  enum class ConeFrame { kFaceVertex, kWorldAxes, kFarthestCorner };
  ConeFrame cone_frame = ConeFrame::kFaceVertex;
  // Turns every face's pattern about its axis by this many degrees (0 = as above), as listing
  // a face's corners from another vertex turns it; varying it measures how much a score owes
  // to the pattern's phase (cefm's own; docs/METHOD.md, "Quality protocol").
  double cone_phase_deg = 0.0;
  // Build each face's cone around its normal filtered at the scale of parts (ConcavityParams;
  // cefm's own) instead of its own normal (Shapira 2008, the paper): a scan's noise tilts a
  // face's own normal by several degrees, and the cone with it.
  bool smoothed_axis = true;
  enum class Outliers { kMedianAbsDeviation, kStdDev, kNone };
  Outliers outliers = Outliers::kMedianAbsDeviation;  // CGAL's rejection rule
  double outlier_mad = 1.5;         // keep |len - median| <= 1.5 MAD (CGAL)
  double outlier_stddev = 1.0;      // keep |len - mean| <= 1 sigma (Shapira 2008)
  bool inverse_angle_weights = true;  // weight rays by 1 / angle to the axis (Shapira 2008)
  double weight_angle_floor_deg = 30.0;  // weights 1 / max(angle, this) (cefm's own, by CGAL r)
  double normalize_alpha = 4.0;     // nsdf = log(x * alpha + 1) / log(alpha + 1) (Shapira 2008)
  // Bilateral smoothing of the raw SDF (Shapira 2008). On a surface read at its own edges
  // (ConcavityParams::noise_angle_deg), over the faces within smoothing_rings face rings
  // (1 by PSB score: dev-set 1-RI 0.229 against 0.248 unsmoothed); with smoothing_rings 0, or
  // on a surface read at the scale, over the faces within smoothing_radius (geodesic, times
  // the square root of the mesh's area; one ring reaches about 0.01 on the benchmark's meshes
  // of 20K faces) and their edge neighbours, so the filter keeps its reach on a scan however
  // finely it is meshed (cefm's own). Both 0 = off.
  int smoothing_rings = 1;
  double smoothing_radius = 0.01;
  double smoothing_range_sigma = 0.1;  // bilateral range sigma, relative to the SDF range
  double smoothing_spatial_sigma = 0.5;  // x rings x mean edge length, or x radius (cefm's own)
  // Shared ray sets (cefm's own): on a mesh with more faces than this, only this many cast
  // rays, spread evenly along the Morton curve; every other face takes the value of the
  // casting face nearest it along the surface, and the smoothing runs over the casting faces
  // (neighbours: casting faces whose faces touch). 0 = every face casts. By the quality
  // protocol (docs/METHOD.md), mean A / B 1-RI: every face casting 0.1179 / 0.1445; 40000
  // 0.1181 / 0.1447; 20000 0.1184 / 0.1433; 10000 0.1181 / 0.1444; 7500 0.1251 / 0.1458; 5000
  // 0.1298 / 0.1503. 10000 and 20000 keep the halves but make the 30K-face cups collapse more
  // often (Cup 1-RI +0.022 at both), so the default stays above the development set's models
  // of 30K faces and shares rays on larger meshes only: on a 1M-face mesh the SDF takes 1 s
  // instead of 6 s (two threads). Lower it for speed on large meshes of simple parts.
  int max_casting_faces = 40000;
  bool morton_order = true;         // cast faces in Morton order (speed only; output unchanged)
  // How a ray skips the face it starts on (cefm's own): 0, exactly, by an Embree filter
  // callback per candidate hit (CGAL skips its own face the same way); > 0, by starting the
  // ray this far along (times the bounding-box diagonal; hits nearer are lost too), with no
  // callbacks at all.
  double self_hit_offset = 1e-5;
};

// Gaussian mixture fitted by EM to the normalised SDF (paper Sec. 3.1; Bilmes 1997).
struct GmmParams {
  // k (paper: 3, or 2 for simple shapes, chosen by hand); 0 = automatic, by BIC over
  // [auto_min_clusters, auto_max_clusters] (docs/METHOD.md step 2). Automatic by PSB score.
  int clusters = 0;
  int auto_min_clusters = 2;        // range searched when clusters == 0 (cefm's own)
  int auto_max_clusters = 4;
  int max_iterations = 200;
  double tolerance = 1e-7;          // stop when the relative log-likelihood change is below
  double variance_floor = 1e-6;     // no component's variance falls below this (cefm's own)
  uint64_t seed = 0x5eed;           // k-means++ initialisation seed (Init::kKmeansPlusPlus)
  // Initial centres before Lloyd and EM: k-means++ (Arthur and Vassilvitskii 2007) or the k
  // quantiles (j + 1/2) / k of the values (cefm's own; the paper does not say; quantiles
  // chosen by PSB score, and they need no seed).
  enum class Init { kKmeansPlusPlus, kQuantiles };
  Init init = Init::kQuantiles;
  // EM on a histogram of this many equal bins over [min, max] when there are more values
  // than bins (each bin weighted by its count, at its mean, with its spread); 0 = EM on every
  // value. A bin is 1/512 of the range, well below any component's width (cefm's own).
  int histogram_bins = 512;
};

// Alpha-expansion graph cut (paper Eqs. 1-4; Boykov, Veksler, Zabih 2001).
struct GraphCutParams {
  double lambda = 1.0;              // weight of e2, the normal-angle term (Eq. 1)
  double mu = 0.8;                  // weight of e3, the SDF-difference term (Eq. 1)
  double eps = 1e-3;                // epsilon in e1, e2, e3 (Eqs. 2-4)
  double convex_edge_factor = 1.0;  // theta multiplier on convex edges (CGAL: 0.08); 1 = paper
  bool normalize_edge_lengths = true;  // l_fg / mean edge length (docs/METHOD.md step 3)
  int max_cycles = 10;              // expansion sweeps over all labels at most
};

// Connected parts after the cut (paper Sec. 3.1, last paragraph).
struct PartsParams {
  int min_faces = 0;                // parts smaller than this merge into a neighbour (cefm's own)
  double min_area_fraction = 0.01;  // ...or with less than this fraction of the area (cefm's own, by score)
};

// Convexity criterion (paper Eq. 5).
struct ConvexityParams {
  double threshold = 0.85;          // a part with C(P) < threshold is split again (Sec. 3.2.1)
  double degenerate_hull_ratio = 1e-12;  // hull volume <= this * bbox_diag^3: flat part, C = 1
                                         // and never split (cefm's own)
};

// Local depth (paper Eq. 7; Lin et al. 2010).
struct LocalDepthParams {
  // N(v). On a surface read at its own edges (ConcavityParams::noise_angle_deg), the paper's
  // N3(v): the vertices within `rings` edge rings of v (Sec. 3.2.2). With rings 0, or on a
  // surface read at the scale, the vertices reached from v along edges through vertices
  // within `radius` of it (and v's one-ring), times the square root of the mesh's area: three
  // rings reach about 0.03 on the benchmark's meshes of 20K faces, and a distance keeps the
  // neighbourhood on a scan however finely it is meshed (cefm's own).
  int rings = 3;
  double radius = 0.03;
  // A vertex with more neighbours than this (the apex of a huge fan, the first corner of a
  // fan-triangulated polygon of thousands of corners) is a hub: N_k(v) enters it but does not
  // pass through it, so LD stays local and takes time linear in the mesh. Meshes from
  // scanners and modellers stay far below it.
  int hub_valence = 256;
};

// Fast-marching split of one part (paper Sec. 3.2.3).
struct SplitParams {
  int samples = 20;                 // uniformly sampled vertices (Sec. 3.2.3)
  int top_pairs = 10;               // pairs by GD, descending, among which max r wins (Eq. 8)
  bool clamp_negative_depth = false;  // sum max(LD, 0) instead of LD (docs/METHOD.md step 7)
  double mu = 0.8;                  // weight of e3 in the smoothing cut (Eq. 1, e2 dropped)
  double eps = 1e-3;                // as in Eqs. 2-4
  bool normalize_edge_lengths = true;  // l_fg / mean edge length in e3 (docs/METHOD.md step 3)
  int max_cycles = 10;              // expansion sweeps of the smoothing cut at most
  // Local solver of the fast marching: the plane wave of Kimmel and Sethian 1998 (the paper's
  // citation) or the circular front of a virtual point source (Novotni and Klein 2002;
  // exact on flat meshes, choose by score).
  enum class GeodesicUpdate { kPlaneWave, kPointSource };
  GeodesicUpdate geodesic_update = GeodesicUpdate::kPlaneWave;
};

// Input repair before segmentation (cefm's own; not in the paper).
struct RepairParams {
  // Welds vertices closer than this times the bounding box diagonal before the exact weld of
  // repair_for_segmentation, e.g. to close glTF seams whose split vertices are not bit-equal;
  // 0 = exact weld only (cefm's own).
  double weld_tolerance = 0.0;
};

// The objects of one file (cefm's own; not in the paper): src/method/objects.h. Components
// (faces connected over manifold edges) that touch or nest make one object, and each object is
// segmented on its own, so that its parts do not depend on what else the file holds and
// identical copies are cut alike; a group of components smaller than min_area_fraction of
// the largest (an eye, a button) joins the object nearest to it instead of being cut as an
// object of its own. The merge hierarchy (`--parts`) still spans the whole file.
struct ObjectParams {
  bool enabled = true;             // false: the whole file is one object
  // Components whose surfaces come this close touch (times the file's bounding-box diagonal):
  // well above rounding, well below any gap a modeller leaves between separate things.
  double touch_distance = 1e-4;
  double min_area_fraction = 0.02;  // smaller groups join the object nearest to them
};

// A coarse stand-in for a finely meshed object (cefm's own; docs/METHOD.md): an object whose
// median edge is shorter than `fine_edge` is segmented on a copy simplified by edge collapse
// until its edges are at least `edge_length` long (geometry/simplify.h; both times the square
// root of the object's area), and each of its faces takes the label of its stand-in face. The
// method's scales are fractions of the object's size, so faces far finer than them add time
// and memory but no detail the parts follow. The benchmark's meshes have median edges of
// 0.0066-0.048 (none is simplified), a 1M-face mesh of such a shape about 0.0015; edges of
// 0.0055 make a stand-in of about 45K faces. With `at_scale` the stand-in's surface is read
// at the scale of parts (ConcavityParams), its face rings not being the input's. By the
// quality protocol on the subdivided dev models (five phases, A / B 1-RI): no stand-in
// 0.1289 / 0.1250; 0.0055 at the scale 0.1299 / 0.1252; 0.008 at the scale 0.1366 / 0.1256;
// 0.0055 at its own edges 0.1326 / 0.1284.
struct LodParams {
  bool enabled = true;
  double fine_edge = 0.005;
  double edge_length = 0.0055;
  bool at_scale = true;
};

// The loop of Sec. 3.2: split until no part changes, with cefm's own guards
// (docs/METHOD.md step 8).
struct IterationParams {
  int max_depth = 6;                // a part is split at most this many times (cefm's own)
  // Both halves of a split need this many faces (cefm's own). 1: none, for the area below
  // does the work at any resolution (50 scored as 30 on the benchmark: the area bound first).
  int min_part_faces = 1;
  // ... and this fraction of the mesh area (cefm's own, by score). With the boundary
  // refinement and the merge at 0.45, five-phase 1-RI A / B (HD, CD): 0.04 0.1072 / 0.1247
  // (0.123 / 0.126, 0.158 / 0.206); 0.035 0.1065 / 0.1248 (0.123 / 0.128, 0.157 / 0.206);
  // 0.03 0.1084 / 0.1247. At 0.42: 0.05 0.1088 / 0.1292, 0.04 0.1072 / 0.1270, 0.035
  // 0.1064 / 0.1268 (B's HD 0.133), 0.03 0.1080 / 0.1266, 0.02 0.1083 / 0.1259 (HD 0.129 /
  // 0.138, 11.2 parts). 0.035 by A with the merge's 0.45 (docs/METHOD.md, the protocol).
  double min_part_area_fraction = 0.035;
};

// The surface at the scale of parts (cefm's own; not in the paper): src/method/concavity.h.
// On a rough surface (a scan) or a very finely meshed one, the crease cut, the boundary
// refinement, the final merge and the SDF's ray cones read the surface over geodesic disks of
// `radius` times the square root of its area: face normals filtered with bilateral weights
// (Zheng, Fu, Au, Tai, IEEE TVCG 2011), so that noise far below the radius averages out while
// sharp creases stay sharp, and each face's most concave principal curvature over its disk;
// the stages then use their `_at_scale` thresholds and geodesic sizes. Elsewhere, and with
// radius 0, each face's own normal and each edge's own angle, with ring counts. Noisy dev
// halves (sigma 0.1% of the diagonal), five-phase 1-RI A / B: 0.28 / 0.30 read at their own
// edges, 0.1333 / 0.1406 with these defaults (0.1060 / 0.1244 as shipped; docs/METHOD.md).
struct ConcavityParams {
  double radius = 0.02;     // disk radius, x sqrt(area); 0 = each face's own
  double range_deg = 20.0;  // bilateral range sigma between two normals (degrees)
  int iterations = 3;       // filter passes, each over the last one's normals
  // The surface is read at the scale only where it is rough: where the median over its
  // manifold edges of |own signed dihedral angle - the angle at the scale| (degrees) is at
  // least this. Below it the surface reads as with radius 0, with the stages' own-edge
  // thresholds; at or above it, with their `_at_scale` ones. 0: always at the scale; 180:
  // never. On the dev models the median is 0-5.7 degrees as the benchmark ships them and
  // 7.5-20 with scan noise of sigma 0.1% of the diagonal (1.6-5.4 on the bearings, whose
  // faces are large beside that noise); 6.5 lies between (docs/METHOD.md).
  double noise_angle_deg = 6.5;
  // A surface so finely meshed that its median disk holds at least this many faces is read at
  // the scale too: the own-edge settings count face rings, which shrink with its faces. The
  // benchmark's dev meshes hold 2-50 (the bearings up to a cup of 30K faces), then 62-78
  // (the four armadillos and three of the busts, 31K-51K faces); subdivided once, about four
  // times as many. 60 lies in that gap and reads the armadillos and busts at the scale: at
  // their own edges they are over-cut along every fold (34 parts an armadillo at 80, 19 at
  // 60). Five-phase 1-RI, halves A / B, clean: 80 0.0968 / 0.1089; 50 and 60 0.0939 /
  // 0.1080; 40 0.0921 / 0.1078, but nine dev meshes hold 37-41 and Cup, Vase and FourLeg
  // lose; 30 0.0937 / 0.1073 (Hand and Mech lose 0.02 each). docs/METHOD.md has the changed
  // versions. 0 = by roughness alone.
  int fine_disk_faces = 60;
};

// Cuts along closed concave creases before the final merge (cefm's own; not in the paper):
// src/method/creases.h. Dev-set 1-RI / HD / CD, halves A and B (docs/METHOD.md): off 0.140 /
// 0.142 / 0.201 and 0.147 / 0.150 / 0.199; these defaults 0.122 / 0.133 / 0.163 and 0.140 /
// 0.148 / 0.194. Chosen on A; every value below was measured on both halves:
// angle_deg 25 / 30 / 40 (weak 5, region 0.01): A 0.1225 / 0.1227 / 0.1233; weak_angle_deg
// 30 (off) / 15 / 7 / 5 / 4 / 3 / 0: A 0.1277 / 0.1270 / 0.1243 / 0.1227 / 0.1166 / 0.1165 /
// 0.1325, B 0.1464 / 0.1441 / 0.1426 / 0.1400 / 0.1404 / 0.1411 / 0.1539 (4 and 3 worsen B's
// HD, 0 adds 4 parts per model); min_region_fraction 0.005 / 0.01 / 0.02: A 0.1229 / 0.1227 /
// 0.1239; min_piece_fraction 0.005 / 0.01: A 0.1227 / 0.1224, B 0.1400 / 0.1397.
struct CreaseParams {
  bool enabled = true;
  double angle_deg = 30.0;      // a crease edge is concave by more than this (dihedral angle)
  double weak_angle_deg = 5.0;  // ...or by more than this, next to a crease face (hysteresis)
  // The same on a surface read at the scale (ConcavityParams): noisy dev halves, phases 0
  // and 144, 10 / 15 / 20: A 0.1151 / 0.1223 / 0.1280, B 0.1389 / 0.1296 / 0.1329.
  double weak_angle_at_scale_deg = 15.0;
  double min_region_fraction = 0.01;  // smaller crease regions join a neighbour (area fraction)
  double min_piece_fraction = 0.01;   // smaller pieces of a cut part join a neighbour
};

// Boundary refinement onto concave creases before the final merge (cefm's own; not in the
// paper): within a band of face rings around every part boundary, faces take the labels of
// the cheapest cut when concave edges are cheap to cut (the min cut in a fuzzy region of Katz
// and Tal 2003, Sec. 4.3; the minima rule of Hoffman and Richards 1984). src/method/refine.h.
// Runs only when the merge does. Chosen with merge.max_concave_fraction by the five-phase
// protocol (docs/METHOD.md), halves A / B, 1-RI: off (threshold 0.18) 0.1181 / 0.1447; these
// defaults 0.1088 / 0.1292, HD 0.131 / 0.150 -> 0.123 / 0.131, CD 0.162 / 0.202 -> 0.160 /
// 0.210, one-part collapses 1.4 a run -> 0. band_rings 6 ties on A (0.1089 / 0.1299) but
// its phase-0 Fish is 0.036 over the quality gate's record; min_piece_area_fraction 0.002
// keeps crease-bound slivers (phase-0 CD 0.198 against 0.182). Every setting measured is in
// docs/METHOD.md.
struct RefineParams {
  bool enabled = true;
  // The faces that may move. On a surface read at its own edges (ConcavityParams::
  // noise_angle_deg), those within band_rings face rings of a boundary; with band_rings 0, or
  // on a surface read at the scale, those within band_width (geodesic, centroid to centroid,
  // times the square root of the mesh's area; eight rings reach about 0.05 on the
  // benchmark's meshes of 20K faces), the same on the surface however finely it is meshed
  // (cefm's own).
  int band_rings = 8;
  double band_width = 0.05;
  double convex_eta = 0.1;                // convex and flat edges' angle weight (Katz and Tal)
  int max_cycles = 5;                     // alpha-expansion sweeps at most
  double min_piece_area_fraction = 0.01;  // smaller parts after the cut join a neighbour
};

// Cuts at narrowings (cefm's own; not in the paper): a part whose width drops sharply is cut
// there, a finger's base, a handle, a neck, even where the surface has no concave crease
// (src/method/narrowing.h). The width is read along the geodesic distance from one end of
// the part: the length of each level set, its area between two levels over their distance
// (the coarea formula), so it does not depend on the tessellation. Runs on the parts the
// final merge's threshold gives; the merge's steps are replayed around the cuts, which a part
// count asked for below the threshold's undoes first. Every value is a ratio or a fraction
// of the part or object. Five-phase 1-RI, halves A / B: off 0.1007 / 0.1171; on, with these
// values, 0.0985 / 0.1141; max_protrusion 2 0.1004 / 0.1148, and its phase-0 Rm fails the
// quality gate (stubby pieces cut); docs/METHOD.md has every value tried.
struct NarrowingParams {
  bool enabled = true;
  // Band width, as a fraction of the part's geodesic extent (its farthest distance from the
  // end the sweep starts at); never finer than twice the part's mean edge length.
  double band_fraction = 0.025;
  // A cut needs the width to grow at least this many times within `window` diameters
  // (width / pi) of it, on one side at least.
  double jump = 2.0;
  double window = 1.0;
  // ... or, where the section is flat (its thickness, the SDF, below flat_section times
  // width / pi: 0.5 is an ellipse three times as wide as thick, 1 a round section), its bulk,
  // width times thickness (a cross-section's area, up to a constant), grows at least
  // thickness_jump times within the same reach (0: widths only). A flat fin's level sets are
  // about as long as those of the round body it meets, but a third as bulky. A round
  // section's bulk grows as its width squared; there the width alone decides (with the bulk
  // at round sections too, a cone's tip is cut). cefm's own, by 1-RI on the dev halves A / B
  // (five phases): 0 0.0985 / 0.1141; 2.5 0.0986 / 0.1102; 3 0.0985 / 0.1101; 3.5 and 4 as 0.
  double thickness_jump = 3.0;
  double flat_section = 0.5;
  // A side that does not widen must be a protrusion: the cut's width over the square root of
  // that side's area (the final merge's p) at most this. A cap (p = 2 sqrt(pi)) is none.
  double max_protrusion = 1.5;
  // Each side of a cut holds at least this fraction of the object's area.
  double min_area_fraction = 0.02;
  // At most this many cuts per part the threshold gives.
  int max_cuts = 8;
};

// A final merge of adjacent parts whose shared boundary is not a concave crease (cefm's own;
// not in the paper: the minima rule of Hoffman and Richards 1984, parts meet along concave
// creases). Pairs merge greedily, the least concave boundary first (src/method/merge.h). Every
// default is cefm's own, by PSB score on the 76 dev models (1-RI / HD / CD, parts): merge
// off 0.226 / 0.228 / 0.335, 12.2; threshold 0.18 0.143 / 0.146 / 0.200, 7.9 (before the
// crease cut; with it 0.131 / 0.140 / 0.178, 9.8); with the crease cut, the boundary
// refinement and 0.42, 0.121 / 0.128 / 0.182, 9.5; at 0.45 with the split loop's area guard
// at 0.035 (the defaults) 0.117 / 0.127 / 0.178, 9.6. The values tried below were measured
// before the crease cut, except max_concave_fraction's.
struct MergeParams {
  bool enabled = true;              // run the pass at the end of the full method
  // What "not concave" means for a shared boundary B (length-weighted over its edges):
  // kConcaveFraction, the fraction of B on concave edges (concave_test) is at most
  // max_concave_fraction; kLocalDepth, the mean local depth (Eq. 7) of B's vertices
  // over the mean length of B's edges is at most max_local_depth (best 0.4: 0.150 / 0.136 /
  // 0.207); kSignedAngle, the mean dihedral angle (concave +, convex -) is at most
  // max_signed_angle_deg (best 0: 0.189 / 0.175 / 0.280). Concave fraction by score.
  enum class Criterion { kConcaveFraction, kLocalDepth, kSignedAngle };
  Criterion criterion = Criterion::kConcaveFraction;
  // kAngle's dev-set 1-RI for (angle, fraction): (5, 0.14) 0.144, (5, 0.16) 0.144,
  // (5, 0.18) 0.143, (5, 0.22) 0.149, (6, 0.16) 0.146, (4, 0.16) 0.149, (10, 0.05) 0.161,
  // (20, 0.1) 0.314.
  double concave_angle_deg = 5.0;
  // With the boundary refinement (RefineParams), boundaries on creases are more concave, so
  // the threshold rises: five-phase 1-RI, A / B, at 0.42 / 0.48: 0.1088 / 0.1292, 0.1086 /
  // 0.1315 (B's CD 0.210 / 0.217); band 6 at 0.36 / 0.42: 0.1117 / 0.1289, 0.1089 / 0.1299.
  // 0.45 with the area guard at 0.05: 0.1092 / 0.1292. With
  // IterationParams::min_part_area_fraction at 0.035 (the default), 0.42 / 0.45:
  // 0.1064 / 0.1268, 0.1065 / 0.1248 (B's HD 0.133 / 0.128); at 0.04, 0.45 / 0.48: 0.1072 /
  // 0.1247, 0.1068 / 0.1279 (B's CD 0.206 / 0.214). Without the refinement 0.18 is best
  // (0.16 / 0.20 lose).
  double max_concave_fraction = 0.45;
  // The same on a surface read at the scale (ConcavityParams::noise_angle_deg), whose
  // filtered angles are smaller across a crease and larger across smooth seams.
  double max_concave_fraction_at_scale = 0.35;
  // Which edges count as concave for kConcaveFraction. kAngle: dihedral angle above
  // concave_angle_deg (dev set 0.143 / 0.143 / 0.197 with 0.18); refining a smooth concave
  // seam shrinks every edge's angle, so a finely meshed smooth model merges into one part
  // (the 100K- and 1M-face revolution shape of bench/ did). kCurvature: the angle over the
  // distance between the edge's two face centroids, times the bounding-box diagonal, above
  // concave_curvature: unchanged by refinement across a smooth seam; a sharp crease's value
  // grows with refinement, so a finer mesh merges less, towards the unmerged method. Dev-set
  // 1-RI with 0.18 for concave_curvature 6 / 10 / 12 / 14 / 16 / 18 / 20: 0.163 / 0.149 /
  // 0.145 / 0.144 / 0.143 / 0.149 / 0.149 (16: HD 0.146, CD 0.200); with 16, fraction 0.16 /
  // 0.22: 0.147 / 0.151. Curvature by robustness, at 0.001 of kAngle's best 1-RI.
  enum class ConcaveTest { kAngle, kCurvature };
  ConcaveTest concave_test = ConcaveTest::kCurvature;
  double concave_curvature = 16.0;
  // The same on a surface read at the scale: noisy dev half A, phases 0 and 144, 6 / 8 / 10:
  // 0.1236 / 0.1223 / 0.1231.
  double concave_curvature_at_scale = 8.0;
  // With kCurvature, an edge concave by more than this angle counts as concave whatever its
  // curvature: a crease between large faces of a coarse mesh is still a crease (20, 30 and
  // 45 score the same on the dev set).
  double sharp_concave_deg = 30.0;
  double max_local_depth = 0.4;
  double max_signed_angle_deg = 0.0;
  // Also require the union's C(P) (Eq. 5) >= ConvexityParams::threshold, unless the smaller
  // side has less than small_area_fraction of the mesh's area. Off by score: with it, 0.191
  // (0.171 with small_area_fraction 0.15) instead of 0.143.
  bool require_convex_union = false;
  double small_area_fraction = 0.0;
  // Granularity: another cut of the merge hierarchy (src/method/merge.h) than the one the
  // threshold gives; 0 = unset. `parts`: exactly that many parts (fewer parts before the
  // merge than asked: all of them, with a warning); it cannot be combined with the other two.
  // `min_parts` / `max_parts`: the threshold's count, raised to at least / lowered to at most
  // this (undoing its last merges, or merging on: across any boundary, then between separate
  // pieces by proximity). No effect when the merge does not run (enabled false, or the
  // initial stage).
  int parts = 0;
  int min_parts = 0;
  int max_parts = 0;
  // A granularity that follows the shape (cefm's own): each pair's value is its
  // boundary_concavity times (patch_reference / p)^patch_exponent, where p is the boundary's
  // length over the square root of the smaller side's area. A protrusion (a finger, a leg, a
  // handle: a ring around a long part) has p near 1 to 1.5 and keeps its cut; a patch (a
  // fold of cloth, a lock of hair, a dimple: a ring around a flat region) has p near
  // 2 sqrt(pi) = 3.5 and merges sooner. p is the same however finely the surface is meshed.
  // 0 turns it off. Five-phase 1-RI, halves A / B, clean: 0 0.1060 / 0.1244; 0.35 0.1007 /
  // 0.1171; 0.5 0.0978 / 0.1155, but from 0.4 up the phase-0 quality gate's Fish category
  // failed (flat fins read as patches). Since a flat tail is cut at its root by the bulk
  // (NarrowingParams::thickness_jump), 0.35 0.0985 / 0.1101; 0.4 (the default) 0.0968 /
  // 0.1089; 0.45 0.0959 / 0.1091 and 0.5 0.0955 / 0.1093, but both with a cup in one part in
  // one phase of five; docs/METHOD.md has every value tried.
  double patch_exponent = 0.4;
  double patch_reference = 2.0;
};

struct Params {
  SdfParams sdf;
  GmmParams gmm;
  GraphCutParams graph_cut;
  PartsParams parts;
  ConvexityParams convexity;
  LocalDepthParams local_depth;
  SplitParams split;
  IterationParams iteration;
  ConcavityParams concavity;
  CreaseParams crease;
  RefineParams refine;
  MergeParams merge;
  NarrowingParams narrowing;
  RepairParams repair;
  ObjectParams objects;
  LodParams lod;
};

// Every parameter as JSON, {"stage": {"name": value, ...}, ...} with keys sorted, as
// `cefm segment --print-params` prints it; `indent` as nlohmann::json's dump (-1: one line).
std::string params_to_json(const Params& params, int indent = 2);

// Every parameter has a range of valid values, listed beside its name in src/api/params.cpp
// (e.g. sdf.rays from 1 to 1024, sdf.cone_angle_deg between 0 and 180 exclusive, an enum
// one of its values); a floating-point value must also be finite and, unless it is 0, of
// normal magnitude (not subnormal).

// Sets one parameter from its name ("sdf.rays") and a JSON value ("12", "0.5", "true").
// Throws cefm::Error (Kind::kUsage) naming the parameter when the name is unknown, or the
// value does not parse, has the wrong type (an integer parameter takes no fraction) or is
// out of the parameter's range (the message gives the range).
void set_param(Params& params, const std::string& name, const std::string& value);
// The same from "stage.name=value", the form `--param` takes.
void set_param(Params& params, const std::string& assignment);

// Checks every parameter against its range, that gmm.auto_min_clusters does not exceed
// gmm.auto_max_clusters, that merge.min_parts does not exceed merge.max_parts (both set), and
// that merge.parts is not set with either. Throws cefm::Error (Kind::kUsage) naming the first parameter out of
// range and giving its range. segment(), sdf(), segment_files() and batch() call it first.
void validate(const Params& params);

// Every parameter's name ("stage.name"), in the order params_to_json's table lists them.
std::vector<std::string> param_names();

}  // namespace cefm
