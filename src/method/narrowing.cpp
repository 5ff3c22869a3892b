#include "method/narrowing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>

#include "core/disjoint_sets.h"
#include "geometry/fast_marching.h"
#include "method/parts.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// One connected piece of a band: its band, area and the sections of other bands it touches.
struct Section {
  int32_t band = 0;
  double area = 0.0;             // of its faces
  double length = 0.0;           // of the level sets through it: its width
  double thickness = 0.0;        // its faces' mean thickness (area-weighted), 0 without one
  std::vector<int32_t> touches;  // ascending
};

struct Cut {
  std::vector<int32_t> far;  // faces of the far side, ascending
  std::vector<int32_t> at;   // faces of the section cut at, ascending
  int32_t branch_tip = -1;   // with no cut: the end of a protrusion on the far side, if any
};

void sort_unique(std::vector<int32_t>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

// Reads one connected piece (faces ascending, `local` their index in it, -1 elsewhere) and
// returns the best cut, or an empty one.
class Reader {
 public:
  Reader(const TriMesh& mesh, const Topology& topo, const NarrowingParams& params, double min_area,
         const std::vector<double>& thickness)
      : mesh_(mesh),
        topo_(topo),
        params_(params),
        min_area_(min_area),
        thickness_(thickness),
        fm_(mesh, topo, FastMarching::Update::kPlaneWave, FastMarching::Start::kEmptyRegion),
        vertex_seen_(static_cast<size_t>(mesh.num_vertices()), 0) {}

  // The sweep from one end of the piece finds a cut: a neck, or the end's own protrusion. A
  // protrusion on the far side (a finger seen from another finger's tip) is crossed by the
  // level sets at a slant, so it is not cut from there: when the sweep finds no other cut,
  // the piece is swept again from that protrusion's end.
  Cut best_cut(const std::vector<int32_t>& faces, const std::vector<int32_t>& local) {
    double total = 0.0;
    for (int32_t f : faces) total += topo_.face_areas[static_cast<size_t>(f)];
    if (total < 2.0 * min_area_ || faces.size() < 2) return {};
    fm_.set_region(faces);
    int32_t start = -1;
    for (int32_t f : faces) {
      const Tri& t = mesh_.triangle(f);
      if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) {
        start = t[0];
        break;
      }
    }
    if (start < 0) return {};
    const int32_t end = farthest(faces, fm_.run({start}));
    if (end < 0) return {};
    Cut first = cut_from(faces, local, end, total);
    if (!first.far.empty() || first.branch_tip < 0) return first;
    return cut_from(faces, local, first.branch_tip, total);
  }

  // The best cut of the sweep from `source`, or an empty one.
  Cut cut_from(const std::vector<int32_t>& faces, const std::vector<int32_t>& local, int32_t source,
               double total) {
    Cut none;
    if (!sweep(faces, source)) return none;
    sections(faces, local);
    const std::vector<Section>& s = sections_;
    const size_t n = s.size();
    // The section the sweep starts in: the near side is the one that holds it.
    int32_t start = 0;
    for (size_t i = 1; i < faces.size(); ++i) {
      if (face_t_[i] < face_t_[static_cast<size_t>(start)]) start = static_cast<int32_t>(i);
    }
    const int32_t start_section = section_of_[static_cast<size_t>(start)];

    // The sections left when c is taken away, in connected sides (side[x] 0 or 1; -2 for c);
    // a cut leaves two. Returns the number of sides (up to 2) and whether there were no more.
    std::vector<int32_t> side(n, -1), stack;
    double side_area[2] = {0.0, 0.0};
    auto split = [&](int32_t c) -> std::pair<int32_t, bool> {
      std::fill(side.begin(), side.end(), -1);
      side[static_cast<size_t>(c)] = -2;
      int32_t sides = 0;
      side_area[0] = side_area[1] = 0.0;
      for (int32_t x0 : s[static_cast<size_t>(c)].touches) {
        if (side[static_cast<size_t>(x0)] != -1) continue;
        if (sides == 2) return {sides, false};
        side[static_cast<size_t>(x0)] = sides;
        stack.assign(1, x0);
        while (!stack.empty()) {
          const int32_t x = stack.back();
          stack.pop_back();
          side_area[sides] += s[static_cast<size_t>(x)].area;
          for (int32_t y : s[static_cast<size_t>(x)].touches) {
            if (side[static_cast<size_t>(y)] == -1) {
              side[static_cast<size_t>(y)] = sides;
              stack.push_back(y);
            }
          }
        }
        ++sides;
      }
      return {sides, true};
    };
    struct Candidate {
      int32_t section;
      double width;
      int32_t onset;
      double jump;
      int32_t near_side;
    };
    std::vector<Candidate> candidates;
    double branch_width = std::numeric_limits<double>::infinity();
    int32_t branch_section = -1, branch_near = 0;
    std::vector<int32_t> seen(n, -1), queue;
    for (size_t ci = 0; ci < n; ++ci) {
      const Section& c = s[ci];
      const int32_t cc = static_cast<int32_t>(ci);
      const double w = s[ci].length;
      if (cc == start_section || !(w > 0.0)) continue;
      const auto [sides, two] = split(cc);
      if (!two || sides != 2) continue;
      const int32_t near_side = side[static_cast<size_t>(start_section)];
      const double near_area = side_area[near_side] + c.area;
      const double far_area = side_area[1 - near_side];
      if (far_area < min_area_ || near_area < min_area_) continue;
      // On each side, the widest section within reach (window diameters, in steps from
      // section to section, each about a band), and how many steps away the width first
      // reaches jump * w.
      const int32_t reach =
          std::max<int32_t>(1, static_cast<int32_t>(std::ceil(params_.window * w / kPi / h_)));
      // A side grows where a section within reach is wide (jump * w) or, where c is flat and
      // a thickness is given, bulky (thickness_jump times c's width times thickness). A round
      // section's bulk grows as its width squared: there the width alone decides.
      const double wide = params_.jump * w;
      const bool flat = c.thickness > 0.0 && c.thickness * kPi < params_.flat_section * w;
      const double bulky = params_.thickness_jump > 0.0 && flat
                               ? params_.thickness_jump * w * c.thickness
                               : std::numeric_limits<double>::infinity();
      double widest[2] = {0.0, 0.0};
      bool grows[2] = {false, false};
      int32_t onset = std::numeric_limits<int32_t>::max();
      seen[ci] = 0;
      queue.clear();
      queue.push_back(cc);
      for (size_t q = 0; q < queue.size(); ++q) {
        const int32_t x = queue[q];
        const int32_t steps = seen[static_cast<size_t>(x)];
        if (x != cc) {
          const Section& sx = s[static_cast<size_t>(x)];
          const int32_t k = side[static_cast<size_t>(x)];
          widest[k] = std::max(widest[k], sx.length);
          if (sx.length >= wide || sx.length * sx.thickness >= bulky) {
            grows[k] = true;
            onset = std::min(onset, steps);
          }
        }
        if (steps == reach) continue;
        for (int32_t y : s[static_cast<size_t>(x)].touches) {
          if (seen[static_cast<size_t>(y)] < 0) {
            seen[static_cast<size_t>(y)] = steps + 1;
            queue.push_back(y);
          }
        }
      }
      for (int32_t x : queue) seen[static_cast<size_t>(x)] = -1;
      const double grow_near = widest[near_side] / w, grow_far = widest[1 - near_side] / w;
      const bool near_grows = grows[near_side], far_grows = grows[1 - near_side];
      if (!near_grows && !far_grows) continue;
      if (!near_grows && w / std::sqrt(near_area) > params_.max_protrusion) continue;
      if (!far_grows && w / std::sqrt(far_area) > params_.max_protrusion) continue;
      if (!far_grows && near_grows) {
        // A protrusion on the far side: remember the narrowest one's end.
        if (w < branch_width) {
          branch_width = w;
          branch_section = cc;
          branch_near = near_side;
        }
        continue;
      }
      candidates.push_back({cc, w, onset, std::max(grow_near, grow_far), near_side});
    }
    if (candidates.empty()) {
      if (branch_section >= 0) {
        split(branch_section);
        double tip_d = -1.0;
        for (size_t i = 0; i < faces.size(); ++i) {
          if (side[static_cast<size_t>(section_of_[i])] != 1 - branch_near) continue;
          const Tri& t = mesh_.triangle(faces[i]);
          for (int k = 0; k < 3; ++k) {
            const double x = face_d_[i][static_cast<size_t>(k)];
            if (x > tip_d || (x == tip_d && t[static_cast<size_t>(k)] < none.branch_tip)) {
              tip_d = x;
              none.branch_tip = t[static_cast<size_t>(k)];
            }
          }
        }
      }
      return none;
    }
    // The narrowest cut, or, among those within a tenth of its width (a finger or a bar is
    // as narrow all along), the one nearest to where the width jumps (the last section of a
    // finger before the palm, not one halfway along it); then the largest jump.
    double narrowest = candidates.front().width;
    for (const Candidate& k : candidates) narrowest = std::min(narrowest, k.width);
    const Candidate* best = nullptr;
    for (const Candidate& k : candidates) {
      if (k.width > 1.1 * narrowest) continue;
      if (!best || k.onset < best->onset || (k.onset == best->onset && k.jump > best->jump)) {
        best = &k;
      }
    }
    const int32_t best_c = best->section;
    split(best_c);
    std::vector<uint8_t> best_side(n, 0);
    for (size_t x = 0; x < n; ++x) best_side[x] = side[x] == 1 - best->near_side ? 1 : 0;
    Cut cut;
    for (size_t i = 0; i < faces.size(); ++i) {
      const int32_t sec = section_of_[i];
      if (best_side[static_cast<size_t>(sec)]) {
        cut.far.push_back(faces[i]);
      } else if (sec == best_c) {
        cut.at.push_back(faces[i]);
      }
    }
    return cut;
  }

 private:
  // Distances from `source` over the piece (the solver's region); false when the piece
  // carries no distance.
  bool sweep(const std::vector<int32_t>& faces, int32_t source) {
    const std::vector<double>& d = fm_.run({source});
    face_t_.assign(faces.size(), 0.0);
    face_d_.assign(faces.size(), {0.0, 0.0, 0.0});
    double far = 0.0, edges = 0.0;
    size_t edge_count = 0;
    for (size_t i = 0; i < faces.size(); ++i) {
      const Tri& t = mesh_.triangle(faces[i]);
      double sum = 0.0;
      int finite = 0;
      for (int k = 0; k < 3; ++k) {
        const double x = d[static_cast<size_t>(t[k])];
        if (std::isfinite(x)) {
          sum += x;
          ++finite;
        }
        edges += topo_.edge_lengths[static_cast<size_t>(
            topo_.face_edges[static_cast<size_t>(faces[i])][static_cast<size_t>(k)])];
        ++edge_count;
      }
      face_t_[i] = finite > 0 ? sum / finite : 0.0;
      for (int k = 0; k < 3; ++k) {
        const double x = d[static_cast<size_t>(t[k])];
        face_d_[i][static_cast<size_t>(k)] = std::isfinite(x) ? x : face_t_[i];
        far = std::max(far, face_d_[i][static_cast<size_t>(k)]);
      }
    }
    if (!(far > 0.0)) return false;
    h_ = std::max(params_.band_fraction * far, 2.0 * edges / static_cast<double>(edge_count));
    bands_ = static_cast<int32_t>(far / h_) + 1;
    last_extent_ = std::max(far - (bands_ - 1) * h_, 0.5 * h_);
    return true;
  }

  int32_t farthest(const std::vector<int32_t>& faces, const std::vector<double>& d) const {
    int32_t best = -1;
    double best_d = -1.0;
    for (int32_t f : faces) {
      for (int32_t v : mesh_.triangle(f)) {
        const double x = d[static_cast<size_t>(v)];
        if (std::isfinite(x) && (x > best_d || (x == best_d && v < best))) {
          best_d = x;
          best = v;
        }
      }
    }
    return best;
  }

  double extent(int32_t band) const { return band == bands_ - 1 ? last_extent_ : h_; }

  // The fraction of a triangle where the linear function with corner values t (sorted) is at
  // most x.
  static double below(const std::array<double, 3>& t, double x) {
    if (x <= t[0]) return 0.0;
    if (x >= t[2]) return 1.0;
    if (x <= t[1])
      return t[1] > t[0] ? (x - t[0]) * (x - t[0]) / ((t[1] - t[0]) * (t[2] - t[0])) : 0.0;
    return t[2] > t[1] ? 1.0 - (t[2] - x) * (t[2] - x) / ((t[2] - t[0]) * (t[2] - t[1])) : 1.0;
  }

  // The sections of the piece and their links.
  void sections(const std::vector<int32_t>& faces, const std::vector<int32_t>& local) {
    const size_t n = faces.size();
    std::vector<int32_t> band(n);
    for (size_t i = 0; i < n; ++i) {
      band[i] = std::min(bands_ - 1, static_cast<int32_t>(face_t_[i] / h_));
    }
    DisjointSets same(n);
    // Faces of a band that share a vertex are one section (a level set crosses rows of faces
    // in a staircase, whose faces of one band may meet at corners only). Each vertex of the
    // piece is visited once, with its faces in the piece: linear in the piece's size even
    // around a vertex of very high valence.
    const Csr& vf = topo_.vertex_faces;
    vertices_.clear();
    for (int32_t f : faces) {
      for (int32_t v : mesh_.triangle(f)) {
        if (!vertex_seen_[static_cast<size_t>(v)]) {
          vertex_seen_[static_cast<size_t>(v)] = 1;
          vertices_.push_back(v);
        }
      }
    }
    for (int32_t v : vertices_) vertex_seen_[static_cast<size_t>(v)] = 0;
    auto around = [&](int32_t v, auto&& visit) {
      for (int32_t k = vf.offsets[static_cast<size_t>(v)];
           k < vf.offsets[static_cast<size_t>(v) + 1]; ++k) {
        const int32_t j = local[static_cast<size_t>(vf.items[static_cast<size_t>(k)])];
        if (j >= 0) visit(j);
      }
    };
    std::vector<std::pair<int32_t, int32_t>> first;  // per band met at a vertex: a face of it
    for (int32_t v : vertices_) {
      first.clear();
      around(v, [&](int32_t j) {
        const int32_t b = band[static_cast<size_t>(j)];
        const auto it =
            std::find_if(first.begin(), first.end(), [b](const auto& x) { return x.first == b; });
        if (it == first.end()) {
          first.emplace_back(b, j);
          return;
        }
        same.unite(it->second, j);
      });
    }
    sections_.clear();
    section_of_.assign(n, -1);
    std::vector<int32_t> id(n, -1);
    for (size_t i = 0; i < n; ++i) {
      const int32_t r = same.find(static_cast<int32_t>(i));
      if (id[static_cast<size_t>(r)] < 0) {
        id[static_cast<size_t>(r)] = static_cast<int32_t>(sections_.size());
        sections_.push_back({band[i], 0.0, 0.0, 0.0, {}});
      }
      section_of_[i] = id[static_cast<size_t>(r)];
    }
    // A section's area is its faces'; its width the area in its band over the band's extent,
    // exactly (the distance is linear over a face): of each face, the part in its own band
    // counts for its section, the part in a neighbouring band for the section of a neighbour
    // in that band, and a part in a band no neighbour is in for none (a fan of long faces
    // would pile a whole disk into one band).
    for (size_t i = 0; i < n; ++i) {
      const double area = topo_.face_areas[static_cast<size_t>(faces[i])];
      sections_[static_cast<size_t>(section_of_[i])].area += area;
      if (!thickness_.empty()) {
        sections_[static_cast<size_t>(section_of_[i])].thickness +=
            area * thickness_[static_cast<size_t>(faces[i])];
      }
      std::array<double, 3> t = face_d_[i];
      std::sort(t.begin(), t.end());
      const int32_t lo = std::min(bands_ - 1, static_cast<int32_t>(t[0] / h_));
      const int32_t hi = std::min(bands_ - 1, static_cast<int32_t>(t[2] / h_));
      if (lo == hi) {
        sections_[static_cast<size_t>(section_of_[i])].length += area / extent(lo);
        continue;
      }
      for (int32_t b = lo; b <= hi; ++b) {
        const double part =
            area * ((b == hi ? 1.0 : below(t, (b + 1) * h_)) - (b == lo ? 0.0 : below(t, b * h_)));
        int32_t to = b == band[i] ? section_of_[i] : -1;
        for (int32_t g : topo_.face_neighbors[static_cast<size_t>(faces[i])]) {
          if (to >= 0) break;
          const int32_t j = g < 0 ? -1 : local[static_cast<size_t>(g)];
          if (j >= 0 && band[static_cast<size_t>(j)] == b) to = section_of_[static_cast<size_t>(j)];
        }
        if (to >= 0) sections_[static_cast<size_t>(to)].length += part / extent(b);
      }
    }
    // Sections of different bands that meet at a vertex touch.
    std::vector<int32_t> met;
    for (int32_t v : vertices_) {
      met.clear();
      around(v, [&](int32_t j) { met.push_back(section_of_[static_cast<size_t>(j)]); });
      sort_unique(met);
      for (size_t x = 0; x < met.size(); ++x) {
        for (size_t y = x + 1; y < met.size(); ++y) {
          Section& a = sections_[static_cast<size_t>(met[x])];
          Section& b = sections_[static_cast<size_t>(met[y])];
          if (a.band == b.band) continue;
          a.touches.push_back(met[y]);
          b.touches.push_back(met[x]);
        }
      }
    }
    for (Section& s : sections_) {
      sort_unique(s.touches);
      if (s.area > 0.0) s.thickness /= s.area;
    }
  }

  const TriMesh& mesh_;
  const Topology& topo_;
  const NarrowingParams& params_;
  double min_area_;
  const std::vector<double>& thickness_;  // per mesh face, or empty
  FastMarching fm_;
  std::vector<double> face_t_;                 // the distance at each face's centroid
  std::vector<std::array<double, 3>> face_d_;  // ... and at its corners
  double h_ = 1.0, last_extent_ = 1.0;
  int32_t bands_ = 1;
  std::vector<Section> sections_;
  std::vector<int32_t> section_of_;
  std::vector<uint8_t> vertex_seen_;  // per mesh vertex, all 0 between reads
  std::vector<int32_t> vertices_;     // the piece's vertices
};

}  // namespace

NarrowingCuts cut_at_narrowings(const TriMesh& mesh, const Topology& topo,
                                const std::vector<int32_t>& labels, const NarrowingParams& params,
                                double object_area, const std::vector<double>& thickness,
                                const std::function<void()>& interrupt) {
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  if (labels.size() != nf || topo.face_areas.size() != nf) {
    throw std::invalid_argument("cut_at_narrowings: labels or topology do not match the mesh");
  }
  if (!thickness.empty() && thickness.size() != nf) {
    throw std::invalid_argument("cut_at_narrowings: thickness does not match the mesh");
  }
  for (int32_t l : labels) {
    if (l < 0) throw std::invalid_argument("cut_at_narrowings: negative label");
  }
  if (nf == 0) return NarrowingCuts{{}, 0, std::vector<uint8_t>(topo.edge_lengths.size(), 0), 0};
  if (!(object_area > 0.0)) {
    object_area = std::accumulate(topo.face_areas.begin(), topo.face_areas.end(), 0.0);
  }
  NarrowingCuts out;
  out.cut_edges.assign(topo.edge_lengths.size(), 0);
  // The connected pieces of each label, in order of their smallest face.
  struct Piece {
    std::vector<int32_t> faces;
    size_t origin = 0;
    int64_t key = 0;  // the input label, or a new one for a far side
  };
  std::deque<Piece> queue;
  {
    const std::vector<int32_t> piece = connected_parts(topo, labels);  // by smallest face
    for (size_t f = 0; f < nf; ++f) {
      const size_t k = static_cast<size_t>(piece[f]);
      if (k == queue.size()) queue.push_back({{}, k, labels[f]});
      queue[k].faces.push_back(static_cast<int32_t>(f));
    }
  }
  std::vector<int> budget(queue.size(), params.enabled ? params.max_cuts : 0);
  std::vector<std::pair<int64_t, std::vector<int32_t>>> done;
  int64_t next_key = static_cast<int64_t>(*std::max_element(labels.begin(), labels.end())) + 1;
  Reader reader(mesh, topo, params, params.min_area_fraction * object_area, thickness);
  std::vector<int32_t> local(nf, -1);
  while (!queue.empty()) {
    Piece p = std::move(queue.front());
    queue.pop_front();
    if (budget[p.origin] <= 0) {
      done.emplace_back(p.key, std::move(p.faces));
      continue;
    }
    if (interrupt) interrupt();
    for (size_t i = 0; i < p.faces.size(); ++i) {
      local[static_cast<size_t>(p.faces[i])] = static_cast<int32_t>(i);
    }
    Cut cut = reader.best_cut(p.faces, local);
    for (int32_t f : p.faces) local[static_cast<size_t>(f)] = -1;
    if (cut.far.empty()) {
      done.emplace_back(p.key, std::move(p.faces));
      continue;
    }
    --budget[p.origin];
    ++out.cuts;
    std::vector<uint8_t>& mark = out.cut_edges;
    std::vector<int32_t> near;
    near.reserve(p.faces.size() - cut.far.size());
    std::set_difference(p.faces.begin(), p.faces.end(), cut.far.begin(), cut.far.end(),
                        std::back_inserter(near));
    for (int32_t f : cut.far) local[static_cast<size_t>(f)] = 1;
    for (int32_t f : cut.at) {
      const auto& fe = topo.face_edges[static_cast<size_t>(f)];
      const auto& fn = topo.face_neighbors[static_cast<size_t>(f)];
      for (int k = 0; k < 3; ++k) {
        if (fn[static_cast<size_t>(k)] >= 0 &&
            local[static_cast<size_t>(fn[static_cast<size_t>(k)])] == 1) {
          mark[static_cast<size_t>(fe[static_cast<size_t>(k)])] = 1;
        }
      }
    }
    for (int32_t f : cut.far) local[static_cast<size_t>(f)] = -1;
    queue.push_back({std::move(near), p.origin, p.key});
    queue.push_back({std::move(cut.far), p.origin, next_key++});
  }
  // Labels in order of each part's smallest face: the pieces of one input label that no cut
  // reached stay one part.
  std::vector<int64_t> key_of(nf, 0);
  for (const auto& [key, faces] : done) {
    for (int32_t f : faces) key_of[static_cast<size_t>(f)] = key;
  }
  std::map<int64_t, int32_t> number;
  out.labels.assign(nf, 0);
  for (size_t f = 0; f < nf; ++f) {
    const auto it = number.emplace(key_of[f], static_cast<int32_t>(number.size())).first;
    out.labels[f] = it->second;
  }
  out.num_labels = static_cast<int32_t>(number.size());
  return out;
}

}  // namespace cefm
