# The flow graph, batch driver and CLI logic, composing kernels/ and io/.
file(GLOB CEFM_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM CEFM_PIPELINE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(cefm_pipeline STATIC ${CEFM_PIPELINE_SOURCES})
target_include_directories(cefm_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(cefm_pipeline PUBLIC cefm_kernels cefm_io TBB::tbb
                      PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt stb::stb cefm_options)
target_compile_definitions(cefm_pipeline PRIVATE CEFM_VERSION="${PROJECT_VERSION}")

add_executable(cefm main.cpp)
target_link_libraries(cefm PRIVATE cefm_pipeline cefm_options)
set_target_properties(cefm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
