// segment_file MESH [OUT.seg]: reads a mesh (OFF, OBJ, PLY, STL, glTF, GLB), segments it with the
// defaults of `cefm segment` and writes one label per input face, one a line, to OUT.seg (or
// to standard output). Exits as the cefm command line does: 3 for a bad mesh, 4 for a file
// that cannot be read or written.
#include <cefm/cefm.h>

#include <iostream>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: segment_file MESH [OUT.seg]\n";
    return 2;
  }
  try {
    cefm::Mesh mesh = cefm::read_mesh(argv[1]);
    cefm::Segmentation s = cefm::segment(mesh);
    if (argc == 3) {
      cefm::write_labels(argv[2], s.labels);
    } else {
      for (int label : s.labels) std::cout << label << "\n";
    }
    std::cerr << argv[1] << ": " << s.num_parts << " parts in " << s.seconds.total << " s (cefm "
              << cefm::version() << ")\n";
  } catch (const cefm::Error& e) {
    std::cerr << "segment_file: " << e.what() << "\n";
    return cefm::exit_code(e.kind());
  }
  return 0;
}
