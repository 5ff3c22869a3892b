file(GLOB CEFM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cefm_bench ${CEFM_BENCH_SOURCES})
target_link_libraries(cefm_bench PRIVATE cefm_pipeline cefm_kernels cefm_io benchmark::benchmark_main CGAL::CGAL
                      cefm_options)
target_compile_definitions(cefm_bench PRIVATE CEFM_DATA_DIR="${CEFM_DATA_DIR}")
set_target_properties(cefm_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
