// Cuts at narrowings (cefm's own; not in the paper): a part whose width drops sharply is cut
// where it is narrowest, a finger's base, a handle, a neck, whether or not the surface
// has a concave crease there (NarrowingParams).
//
// How a part is read. Fast marching inside the part from one vertex finds the farthest vertex
// e (one end of the part); the distance d from e sweeps the part. Faces fall into bands of d
// (the band width h is NarrowingParams::band_fraction of the largest d, never below twice the
// part's mean edge length); the faces of a band that share a vertex form a section, a piece
// of cross-section. A section's width is the area of its band it covers over h, the length
// of the level sets through it (the coarea formula, |grad d| = 1), computed exactly on each
// face (d is linear there), so it does not depend on the tessellation. Sections of
// neighbouring bands that touch are linked: a branching chain of cross-sections (fingers
// branch off a palm, a tail off a body).
//
// Where a part is cut. A section c of width w is a cut when
//  - taking c away leaves two connected sides: the near one, which holds e, and the far one;
//  - each side holds at least min_area_fraction of the object's area;
//  - within window * w / pi of c (a diameter, for a round cross-section; counted in steps
//    from section to section), the width reaches jump * w on at least one side, or, where
//    c is flat (given a thickness per face, the SDF: c's mean thickness below flat_section
//    times w / pi), the bulk (width times mean thickness, a cross-section's area up to a
//    constant) reaches thickness_jump times c's: a flat fin's level sets are about as long
//    as those of the round body it meets, but far less bulky;
//  - a side where it does not is a protrusion: w / sqrt(its area) <= max_protrusion (a
//    finger's is about 1, a cap's 2 sqrt(pi), so a dome or the tip of a cone is no cut).
// A neck widens on both sides, the end's own protrusion on the far side only. A protrusion
// on the far side (a finger seen from another finger's tip) is crossed by the level sets at
// a slant and is not cut from e: when the sweep has no other cut, the part is swept again
// from the end of the narrowest such protrusion. Of the cuts of a sweep, those within a tenth
// of the narrowest one's width compete (a finger or a bar is as narrow all along): the one
// fewest steps from where the width reaches jump * w wins (the last section of a finger
// before the palm), then the largest growth, then the first section. c stays on the near
// side, the far side becomes a part of its own, and both parts are read again, up to
// max_cuts cuts per input part. Sequential and deterministic.
#pragma once

#include <cefm/params.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "core/topology.h"
#include "core/tri_mesh.h"

namespace cefm {

struct NarrowingCuts {
  std::vector<int32_t> labels;  // per face, 0..num_labels-1 in order of each part's smallest face
  int32_t num_labels = 0;
  std::vector<uint8_t> cut_edges;  // per edge: 1 where a cut separates its two faces
  int cuts = 0;
};

// The cuts of every connected part of `labels` (per face, >= 0; a label's faces need not be
// connected: each connected piece is read on its own). `object_area` is the area the
// min_area_fraction is of (0: the mesh's); `thickness`, per face or empty, the one the bulk is
// read with (empty: widths only). Throws std::invalid_argument when the labels or the
// thickness do not match the mesh or a label is negative. `interrupt`, when given, is called
// before each sweep and may throw to stop.
NarrowingCuts cut_at_narrowings(const TriMesh& mesh, const Topology& topo,
                                const std::vector<int32_t>& labels, const NarrowingParams& params,
                                double object_area = 0.0, const std::vector<double>& thickness = {},
                                const std::function<void()>& interrupt = {});

}  // namespace cefm
