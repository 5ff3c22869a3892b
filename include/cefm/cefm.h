// cefm: segments triangle meshes into meaningful parts with the CEFM method (Zhang, Lian,
// Liu, Xiao, "CEFM: A Heuristic Mesh Segmentation Method based on Convexity Estimation and
// Fast Marching", GRAPP 2015), and scores segmentations with the Princeton Segmentation
// Benchmark's metrics.
//
//   #include <cefm/cefm.h>
//   cefm::Mesh mesh = cefm::read_mesh("chair.off");   // OFF, OBJ, PLY, STL, glTF, GLB
//   cefm::Segmentation s = cefm::segment(mesh);        // the defaults of `cefm segment`
//   cefm::write("chair.seg", mesh, s);                 // one label per input face
//
// Every failure is a cefm::Error; the library never prints and never exits. Build against
// the installed package with find_package(cefm CONFIG REQUIRED) and cefm::cefm.
#pragma once

#include <cefm/batch.h>
#include <cefm/error.h>
#include <cefm/evaluate.h>
#include <cefm/mesh.h>
#include <cefm/params.h>
#include <cefm/segment.h>
#include <cefm/version.h>
#include <cefm/write.h>
