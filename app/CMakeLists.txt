# The `cefm` command line: one file per subcommand over the library.
file(GLOB CEFM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM CEFM_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(cefm_app STATIC ${CEFM_APP_SOURCES})
target_include_directories(cefm_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cefm_app PUBLIC cefm_internal TBB::tbb CLI11::CLI11
                      PRIVATE nlohmann_json::nlohmann_json fmt::fmt stb::stb cefm_options)

add_executable(cefm main.cpp)
target_link_libraries(cefm PRIVATE cefm_app cefm_options)
set_target_properties(cefm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
