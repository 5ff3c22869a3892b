# Analytic shapes for tests and benchmarks only; not part of the library.
add_library(cefm_testing STATIC files.cpp shapes.cpp variants.cpp)
target_include_directories(cefm_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cefm_testing PUBLIC cefm_internal PRIVATE cefm_options)
