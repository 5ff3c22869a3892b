# The cefm library, libcefm: the public API of include/cefm (api/, batch/) over the method
# (method/), its geometry backends (geometry/), the shared core (core/), readers and writers
# (io/), the PSB metrics (eval/) and the renderer (render/). Only include/cefm is installed;
# every dependency is private, so a consumer of the shared library needs none of them.
file(GLOB_RECURSE CEFM_LIBRARY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM CEFM_LIBRARY_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/geometry/convex_hull_cgal.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/geometry/simplify_cgal.cpp)

configure_file(${PROJECT_SOURCE_DIR}/include/cefm/version.h.in
               ${PROJECT_BINARY_DIR}/include/cefm/version.h @ONLY)

# CGAL is header-heavy: it lives in these two translation units, compiled on their own.
add_library(cefm_cgal OBJECT geometry/convex_hull_cgal.cpp geometry/simplify_cgal.cpp)
set_target_properties(cefm_cgal PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(cefm_cgal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cefm_cgal PRIVATE Eigen3::Eigen CGAL::CGAL cefm_options)

add_library(cefm_lib ${CEFM_LIBRARY_SOURCES} $<TARGET_OBJECTS:cefm_cgal>)
add_library(cefm::cefm ALIAS cefm_lib)
set_target_properties(cefm_lib PROPERTIES
  OUTPUT_NAME cefm EXPORT_NAME cefm POSITION_INDEPENDENT_CODE ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_compile_features(cefm_lib PUBLIC cxx_std_17)
target_include_directories(cefm_lib
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cefm_lib PRIVATE
  Eigen3::Eigen TBB::tbb embree Boost::graph CGAL::CGAL TinyGLTF::TinyGLTF
  nlohmann_json::nlohmann_json fmt::fmt stb::stb $<BUILD_INTERFACE:cefm_options>)

# What code inside the project (the CLI, tests, benchmarks) uses beyond the public API: the
# internal headers of src/ and what they include (Eigen, oneTBB, nlohmann-json).
add_library(cefm_internal INTERFACE)
target_include_directories(cefm_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cefm_internal INTERFACE cefm_lib Eigen3::Eigen TBB::tbb
                      nlohmann_json::nlohmann_json)
