include(GoogleTest)

# cefm_add_test(NAME SOURCES... LABELS label... [LIBS lib...]): one GoogleTest executable
# linked to the library with its internal headers and the test shapes (plus LIBS, e.g.
# cefm_app), every case registered
# with CTest under the given labels. Its main is test_main.cpp: CEFM_TEST_THREADS=N in the
# environment limits the run to N oneTBB threads.
function(cefm_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LABELS;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp)
  target_link_libraries(${name} PRIVATE cefm_internal cefm_testing GTest::gtest TBB::tbb
                        cefm_options ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE CEFM_DATA_DIR="${CEFM_DATA_DIR}"
                             CEFM_BINARY_DIR="${CMAKE_BINARY_DIR}"
                             CEFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

cefm_add_test(test_mesh SOURCES test_mesh.cpp LABELS unit)
cefm_add_test(test_fast_marching SOURCES test_fast_marching.cpp test_split.cpp LABELS unit)
cefm_add_test(test_metrics SOURCES test_metrics.cpp LABELS unit)
cefm_add_test(test_metrics_psb SOURCES test_metrics_psb.cpp LABELS psb LIBS)
cefm_add_test(test_sdf SOURCES test_sdf.cpp LABELS unit)
cefm_add_test(test_stage2_geom SOURCES test_convexity.cpp test_local_depth.cpp LABELS unit)
cefm_add_test(test_stage1 SOURCES test_gmm.cpp test_graph_cut.cpp test_segments.cpp LABELS unit)
cefm_add_test(test_sdf_cgal SOURCES test_sdf_cgal.cpp LABELS psb-slow LIBS CGAL::CGAL)
cefm_add_test(test_io SOURCES test_io.cpp LABELS io LIBS)
cefm_add_test(test_psb SOURCES test_psb.cpp LABELS psb LIBS cefm_app)
cefm_add_test(test_gltf SOURCES test_gltf.cpp LABELS gltf LIBS cefm_app nlohmann_json::nlohmann_json)
cefm_add_test(test_gltf_parts SOURCES test_gltf_parts.cpp LABELS gltf LIBS cefm_app
              nlohmann_json::nlohmann_json)
cefm_add_test(test_bad_inputs SOURCES test_bad_inputs.cpp LABELS io LIBS nlohmann_json::nlohmann_json)
if(TARGET test_bad_inputs)
  add_dependencies(test_bad_inputs cefm)
endif()
cefm_add_test(test_stl SOURCES test_stl.cpp LABELS io)
if(TARGET test_stl)
  add_dependencies(test_stl cefm)
endif()
cefm_add_test(test_render SOURCES test_render.cpp LABELS unit LIBS cefm_app embree)
cefm_add_test(test_view SOURCES test_view.cpp LABELS unit LIBS cefm_app nlohmann_json::nlohmann_json)
cefm_add_test(test_flow SOURCES test_flow.cpp LABELS pipeline LIBS cefm_app)
if(TARGET test_flow)
  add_dependencies(test_flow cefm)
endif()
cefm_add_test(test_batch_crash SOURCES test_batch_crash.cpp LABELS pipeline LIBS nlohmann_json::nlohmann_json)
if(TARGET test_batch_crash)
  add_dependencies(test_batch_crash cefm)
endif()
cefm_add_test(test_gltf_uris SOURCES test_gltf_uris.cpp LABELS io LIBS TinyGLTF::TinyGLTF
              nlohmann_json::nlohmann_json)
if(TARGET test_gltf_uris)
  add_dependencies(test_gltf_uris cefm)
endif()
cefm_add_test(test_odd_inputs SOURCES test_odd_inputs.cpp LABELS unit
              LIBS nlohmann_json::nlohmann_json)
cefm_add_test(test_merge SOURCES test_merge.cpp LABELS unit)
cefm_add_test(test_creases SOURCES test_creases.cpp LABELS unit)
cefm_add_test(test_narrowing SOURCES test_narrowing.cpp LABELS unit)
cefm_add_test(test_lod SOURCES test_lod.cpp LABELS unit)
cefm_add_test(test_objects SOURCES test_objects.cpp LABELS unit)
cefm_add_test(test_metamorphic SOURCES test_metamorphic.cpp LABELS psb-slow)
cefm_add_test(test_granularity SOURCES test_granularity.cpp LABELS unit)
cefm_add_test(test_granularity_data SOURCES test_granularity_data.cpp LABELS gltf)
cefm_add_test(test_api SOURCES test_api.cpp test_params.cpp test_data_rule.cpp LABELS unit)
cefm_add_test(test_quality_gate SOURCES test_quality_gate.cpp LABELS psb-slow LIBS cefm_app nlohmann_json::nlohmann_json)
# GCC 12 reports a false maybe-uninitialized inside CGAL's SDF_calculation.h (a
# boost::optional) at some optimisation levels; it is CGAL's code, not cefm's.
if(TARGET test_sdf_cgal AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(test_sdf_cgal PRIVATE -Wno-maybe-uninitialized)
endif()
# Slurm job array end to end on a private one-node cluster (skips, 77, where Slurm or the data
# is absent, outside CI only: tests/require.sh).
add_test(NAME slurm_array COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm/test_slurm.sh
         $<TARGET_FILE:cefm> ${CEFM_DATA_DIR})
set_tests_properties(slurm_array PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 900)
# The skip rule of tests/require.sh (skip outside CI, fail under CI=true) and the Slurm test's
# use of it, with stand-in Slurm commands.
add_test(NAME require_rules COMMAND bash ${PROJECT_SOURCE_DIR}/tests/test_require.sh)
set_tests_properties(require_rules PROPERTIES LABELS unit TIMEOUT 120)
# scripts/update-quality-baseline.py records better scores and refuses worse ones.
add_test(NAME quality_baseline_script
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_update_quality_baseline.py)
set_tests_properties(quality_baseline_script PROPERTIES LABELS unit TIMEOUT 120)
# scripts/quality-halves.py: the dev set's two halves and the mean over ray phases.
add_test(NAME quality_halves_script
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_quality_halves.py)
set_tests_properties(quality_halves_script PROPERTIES LABELS unit TIMEOUT 120)
# The ThreadSanitizer lane's self-check (scripts/tsan.sh): a clean and a racy parallel loop.
if(CEFM_TSAN)
  add_executable(tsan_canary tsan_canary.cpp)
  target_link_libraries(tsan_canary PRIVATE cefm_internal TBB::tbb cefm_options)
endif()
# The installed package: headers, library, CLI and CMake config in a temporary prefix, and
# examples/cpp built against it giving the CLI's labels; the Python package too, when built.
if(CEFM_PYTHON_PACKAGE)
  set(python ${Python3_EXECUTABLE})
else()
  set(python "")
endif()
add_test(NAME install_consumer
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/test_install.sh ${CMAKE_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${CEFM_DATA_DIR} ${CMAKE_CXX_COMPILER} ${python})
set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 600)
# The packages (tests/package), both over this build tree: the wheel of pyproject.toml into a
# fresh venv and out again, and the .deb of CPack through apt-get install and remove --purge.
# The second installs into /usr, so it runs alone; other tests take cefm from the build tree
# (PYTHONPATH=build/python, RPATHs into it) all the same. Only unsanitized builds make
# packages worth shipping.
if(CEFM_PYTHON_PACKAGE)
  add_test(NAME package_wheel
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/package/test_wheel.sh ${CMAKE_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR} ${CEFM_DATA_DIR} ${PROJECT_VERSION} ${Python3_EXECUTABLE})
  add_test(NAME package_deb
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/package/test_deb.sh ${CMAKE_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR} ${CEFM_DATA_DIR} ${PROJECT_VERSION} ${CMAKE_CXX_COMPILER})
  set_tests_properties(package_wheel package_deb PROPERTIES
                       LABELS package SKIP_RETURN_CODE 77 TIMEOUT 600)
  set_tests_properties(package_deb PROPERTIES RUN_SERIAL ON)
endif()
# The pages of `cefm view` in headless Chromium, offline (tests/browser/test_view.js):
# drawing, part colours, hover, click, toggles, --compare, a batch index and a 1M-face mesh.
# Screenshots go to build/browser. Skips (77) without chromium or puppeteer-core outside CI.
find_program(CEFM_NODE node)
if(CEFM_NODE)
  add_test(NAME browser_view
           COMMAND ${CEFM_NODE} ${PROJECT_SOURCE_DIR}/tests/browser/test_view.js
                   $<TARGET_FILE:cefm> ${CEFM_DATA_DIR} ${CMAKE_BINARY_DIR}/browser)
else()
  add_test(NAME browser_view
           COMMAND bash -c "source '${PROJECT_SOURCE_DIR}/tests/require.sh'; cefm_missing 'node (Debian package nodejs)'")
endif()
set_tests_properties(browser_view PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 1800)
# `--node-per-part` GLBs in three.js's GLTFLoader, in headless Chromium, offline
# (tests/browser/test_gltf_parts.js): one object per part per mesh instance, named
# <node>.part<N>, under its node; skins and morph targets kept. Screenshots go to
# build/browser_gltf_parts. Skips (77) without chromium, puppeteer-core or the data outside CI.
if(CEFM_NODE)
  add_test(NAME browser_gltf_parts
           COMMAND ${CEFM_NODE} ${PROJECT_SOURCE_DIR}/tests/browser/test_gltf_parts.js
                   $<TARGET_FILE:cefm> ${CEFM_DATA_DIR} ${CMAKE_BINARY_DIR}/browser_gltf_parts)
else()
  add_test(NAME browser_gltf_parts
           COMMAND bash -c "source '${PROJECT_SOURCE_DIR}/tests/require.sh'; cefm_missing 'node (Debian package nodejs)'")
endif()
set_tests_properties(browser_gltf_parts PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 1800)

# The Blender add-on inside Debian's headless Blender (tests/blender, pytest in Blender's
# Python): labels equal to the command line's on OBJ, PLY, STL and GLB files, the Parts
# slider, separate, undo, error reports, cancel, the panel, and the zip through Blender's
# installer.
find_program(CEFM_BLENDER blender)
find_program(CEFM_XVFB_RUN xvfb-run)
set(blender_env
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;CEFM_CLI=$<TARGET_FILE:cefm>;CEFM_BINARY_DIR=${PROJECT_BINARY_DIR};CEFM_DATA_DIR=${CEFM_DATA_DIR};CMAKE_COMMAND=${CMAKE_COMMAND}")
if(CEFM_BLENDER)
  add_test(NAME blender_addon
           COMMAND ${CEFM_BLENDER} -b --factory-startup --python-exit-code 1
                   --python ${PROJECT_SOURCE_DIR}/tests/blender/run.py)
  set_tests_properties(blender_addon PROPERTIES ENVIRONMENT
    "${blender_env};CEFM_BLENDER_OUT=${CMAKE_BINARY_DIR}/blender")
else()
  add_test(NAME blender_addon
           COMMAND bash -c "source '${PROJECT_SOURCE_DIR}/tests/require.sh'; cefm_missing 'blender (Debian package blender)'")
endif()
# The same with Blender's window, under Xvfb (tests/blender/window.py): the operator invoked
# as the button does, its progress, Esc, the panel opened by a click, and the viewport's
# pixels. Screenshots go to build/blender-window.
if(CEFM_BLENDER AND CEFM_XVFB_RUN)
  add_test(NAME blender_window
           COMMAND ${CEFM_XVFB_RUN} -a -s "-screen 0 1280x800x24"
                   ${CEFM_BLENDER} --factory-startup --enable-event-simulate
                   --python ${PROJECT_SOURCE_DIR}/tests/blender/window.py)
  set_tests_properties(blender_window PROPERTIES ENVIRONMENT
    "${blender_env};CEFM_BLENDER_OUT=${CMAKE_BINARY_DIR}/blender-window")
else()
  add_test(NAME blender_window
           COMMAND bash -c "source '${PROJECT_SOURCE_DIR}/tests/require.sh'; cefm_missing 'blender and xvfb-run (Debian packages blender, xvfb)'")
endif()
set_tests_properties(blender_addon blender_window PROPERTIES
                     LABELS blender SKIP_RETURN_CODE 77 TIMEOUT 900)
# Esc must stop a run within seconds: nothing else competes for the cores meanwhile.
set_tests_properties(blender_window PROPERTIES RUN_SERIAL ON)
