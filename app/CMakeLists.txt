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

# What `cefm view` writes into its pages, compiled in (cmake/cefmEmbed.cmake): three.js from
# node_modules (pinned by package-lock.json; scripts/install-deps.sh runs `npm ci`) and the
# page's own script and style.
set(CEFM_THREE_JS ${PROJECT_SOURCE_DIR}/node_modules/three/build/three.cjs)
if(NOT EXISTS ${CEFM_THREE_JS})
  message(WARNING "cefm: ${CEFM_THREE_JS} is missing (run `npm ci` in the source tree): "
                  "`cefm view` will refuse to write pages")
endif()
set(CEFM_EMBEDDED)
foreach(item "three_js|${CEFM_THREE_JS}" "view_js|${CMAKE_CURRENT_SOURCE_DIR}/view_page/view.js"
        "view_css|${CMAKE_CURRENT_SOURCE_DIR}/view_page/view.css")
  string(REPLACE "|" ";" item "${item}")
  list(GET item 0 name)
  list(GET item 1 input)
  set(output ${CMAKE_CURRENT_BINARY_DIR}/embedded_${name}.cpp)
  set(depends ${PROJECT_SOURCE_DIR}/cmake/cefmEmbed.cmake)
  if(EXISTS ${input})
    list(APPEND depends ${input})
  endif()
  add_custom_command(OUTPUT ${output}
                     COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${output} -DNAME=${name}
                             -P ${PROJECT_SOURCE_DIR}/cmake/cefmEmbed.cmake
                     DEPENDS ${depends} VERBATIM)
  list(APPEND CEFM_EMBEDDED ${output})
endforeach()
target_sources(cefm_app PRIVATE ${CEFM_EMBEDDED})
