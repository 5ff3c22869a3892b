# Pure geometry and optimisation: no IO, no flow graph.
file(GLOB CEFM_KERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM CEFM_KERNEL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/convex_hull_cgal.cpp)

# CGAL is header-heavy: it lives in this one translation unit, built as its own library.
add_library(cefm_cgal STATIC convex_hull_cgal.cpp)
target_include_directories(cefm_cgal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(cefm_cgal PUBLIC Eigen3::Eigen PRIVATE CGAL::CGAL cefm_options)

add_library(cefm_kernels STATIC ${CEFM_KERNEL_SOURCES})
target_include_directories(cefm_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(cefm_kernels PUBLIC Eigen3::Eigen TBB::tbb
                      PRIVATE embree cefm_cgal cefm_options)
