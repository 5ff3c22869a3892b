# Compiler options shared by every cefm target, carried by INTERFACE targets so that no
# global flag is set.

add_library(cefm_warnings INTERFACE)
target_compile_options(cefm_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local
                       -Wno-unused-parameter)
if(CEFM_WERROR)
  target_compile_options(cefm_warnings INTERFACE -Werror)
endif()

# UBSan's vptr check is off: oneTBB's flow graph (its headers, oneapi/tbb/detail/
# _flow_graph_impl.h) downcasts task objects through a base it allocated them as, which the
# check reports although the object is of the right dynamic type at use.
add_library(cefm_sanitize INTERFACE)
if(CEFM_SANITIZE)
  target_compile_options(cefm_sanitize INTERFACE -fsanitize=address,undefined
                         -fno-sanitize=vptr -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(cefm_sanitize INTERFACE -fsanitize=address,undefined)
endif()

# ThreadSanitizer (-DCEFM_TSAN=ON; not together with CEFM_SANITIZE): scripts/tsan.sh runs the
# suites of the loops of src/core/parallel.h with it (the kernels, the merge, segment() and
# sdf(), the PSB runner), not the flow graph of segment_files and batch: Debian's oneTBB and
# Embree are not instrumented; scripts/tsan.sh and tests/tsan.supp say what that hides.
option(CEFM_TSAN "Build with ThreadSanitizer" OFF)
if(CEFM_TSAN)
  if(CEFM_SANITIZE)
    message(FATAL_ERROR "CEFM_TSAN and CEFM_SANITIZE cannot be combined")
  endif()
  target_compile_options(cefm_sanitize INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(cefm_sanitize INTERFACE -fsanitize=thread)
endif()

add_library(cefm_options INTERFACE)
target_link_libraries(cefm_options INTERFACE cefm_warnings cefm_sanitize)
if(CEFM_SERIAL)
  target_compile_definitions(cefm_options INTERFACE CEFM_SERIAL=1)
endif()

# The data folder beside the project (../shared/data): tests skip when it is absent (fail
# under CI, tests/test_data.h); benchmarks skip.
set(CEFM_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder holding psb/ and gltf/ test data")
get_filename_component(CEFM_DATA_DIR "${CEFM_DATA_DIR}" ABSOLUTE)
