# Programs that use an installed cefm, as any other project would:
#   cmake -S examples/cpp -B build-examples -DCMAKE_PREFIX_PATH=/where/cefm/is/installed
#   cmake --build build-examples
cmake_minimum_required(VERSION 3.22)
project(cefm_examples LANGUAGES CXX)

find_package(cefm 0.1 CONFIG REQUIRED)

# segment_file MESH [OUT.seg]: the labels of `cefm segment MESH -o OUT.seg`.
add_executable(segment_file segment_file.cpp)
target_link_libraries(segment_file PRIVATE cefm::cefm)

# segment_arrays: a mesh built in memory, column-major as Eigen keeps it, with options.
add_executable(segment_arrays segment_arrays.cpp)
target_link_libraries(segment_arrays PRIVATE cefm::cefm)
