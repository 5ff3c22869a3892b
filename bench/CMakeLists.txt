file(GLOB CEFM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cefm_bench ${CEFM_BENCH_SOURCES})
target_link_libraries(cefm_bench PRIVATE cefm_app cefm_internal cefm_testing benchmark::benchmark_main CGAL::CGAL
                      cefm_options)
target_compile_definitions(cefm_bench PRIVATE CEFM_DATA_DIR="${CEFM_DATA_DIR}")
set_target_properties(cefm_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# GCC 12 reports a false maybe-uninitialized inside CGAL's SDF_calculation.h (a
# boost::optional) at some optimisation levels; it is CGAL's code, not cefm's.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(bench_cgal.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
