# libFuzzer targets, one per reader (fuzz_off, fuzz_obj, fuzz_ply, fuzz_stl, fuzz_seg,
# fuzz_gltf, fuzz_glb) and fuzz_glb_roundtrip for the GLB writer (write, then read back). Clang only
# (-fsanitize=fuzzer). The readers and writers are compiled again here with coverage
# instrumentation and ASan + UBSan, into their own library, so the normal build is untouched.
# scripts/fuzz.sh configures, builds, seeds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CEFM_BUILD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

set(CEFM_FUZZ_SANITIZERS "address,undefined" CACHE STRING
    "Sanitizers the fuzz targets run under, besides the fuzzer itself")
set(cefm_fuzz_flags -fsanitize=${CEFM_FUZZ_SANITIZERS} -fno-sanitize-recover=all
    -fno-omit-frame-pointer -g)

file(GLOB CEFM_FUZZ_IO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/io/*.cpp)
add_library(cefm_fuzz_io STATIC ${CEFM_FUZZ_IO_SOURCES})
target_include_directories(cefm_fuzz_io PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src
                           ${PROJECT_SOURCE_DIR}/include)
target_compile_options(cefm_fuzz_io PRIVATE -fsanitize=fuzzer-no-link ${cefm_fuzz_flags})
target_link_libraries(cefm_fuzz_io PUBLIC Eigen3::Eigen
                      PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json stb::stb)

foreach(format off obj ply stl seg gltf glb glb_roundtrip)
  add_executable(fuzz_${format} fuzz_${format}.cpp)
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer ${cefm_fuzz_flags}
                         -Wall -Wextra)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer,${CEFM_FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${format} PRIVATE cefm_fuzz_io)
  set_target_properties(fuzz_${format} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                        ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
add_custom_target(cefm_fuzz DEPENDS fuzz_off fuzz_obj fuzz_ply fuzz_stl fuzz_seg fuzz_gltf
                  fuzz_glb fuzz_glb_roundtrip)
