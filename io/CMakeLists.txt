# Readers and writers. Uses the Mesh type of kernels/ and nothing else there.
file(GLOB CEFM_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cefm_io STATIC ${CEFM_IO_SOURCES})
target_include_directories(cefm_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(cefm_io PUBLIC cefm_kernels PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json
                      stb::stb cefm_options)
