// Writing segmentations: labels as `.seg`, and the labelled mesh as coloured PLY or OBJ+MTL.
//
// Every file is written atomically: bytes go to a temporary file in the same folder, are
// flushed and fsync'ed, then renamed over the target, so a reader never sees a half-written
// file and a failure leaves any previous file untouched. Positions and triangles are the
// input's (before any repair), with one label per triangle; colours come from io/palette.h.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "io/result.h"
#include "core/tri_mesh.h"

namespace cefm::io {

// Writes `bytes` to `path` through `.<name>.tmp-<pid>-<counter>` in the same folder + rename.
// On any failure (a full disk, a file-size limit, an I/O error) the temporary file is
// removed and a kIo error names the file and the step that failed. The writer holds an
// exclusive flock(2) on its temporary file from its creation until it is renamed, which is
// how remove_stale_temporary tells a running writer's file from one a killed run left. A
// target that exists and is a device or a pipe (/dev/null, /dev/stdout) is written in place:
// there is no file to replace. A process killed by SIGXFSZ cannot remove its temporary file:
// the `cefm` command ignores that signal, so a size limit is an error like any other.
Status write_file_atomic(const std::string& path, std::string_view bytes);

// True when `file` (a name, no folder) is one of write_file_atomic's temporary names; then
// `output`, when given, is set to the name of the file it was writing.
bool is_temporary_name(const std::string& file, std::string* output = nullptr);

// Removes `path`, a temporary file of write_file_atomic, unless its writer is still running
// (it holds the file's lock) or the file cannot be opened to take the lock (another user's).
// True when it was removed.
bool remove_stale_temporary(const std::string& path);

// One label a line, newline-terminated (the PSB `.seg` format read by parse_seg).
std::string format_seg(const std::vector<int32_t>& labels);
Status write_seg(const std::string& path, const std::vector<int32_t>& labels);

// Binary little-endian PLY: vertices as double x, y, z; faces as `list uchar int
// vertex_indices`, uchar red, green, blue (the part colour) and int `segment` (the label).
// write_* gives kInvalid when labels.size() != triangles.size() or an index is out of range;
// format_* throws std::invalid_argument then.
std::string format_ply_segmented(const std::vector<Vec3>& positions,
                                 const std::vector<Tri>& triangles,
                                 const std::vector<int32_t>& labels);
Status write_ply_segmented(const std::string& path, const std::vector<Vec3>& positions,
                           const std::vector<Tri>& triangles, const std::vector<int32_t>& labels);

// OBJ with one group `g part_<k>` + `usemtl part_<k>` per label k (ascending), the faces of a
// part in input order, and `<stem>.mtl` beside it with each part's colour as Kd. Vertices keep
// the input order; coordinates are written with round-trip precision. Both files atomic.
Status write_obj_segmented(const std::string& path, const std::vector<Vec3>& positions,
                           const std::vector<Tri>& triangles, const std::vector<int32_t>& labels);

}  // namespace cefm::io
