# The Python package `cefm` for Debian's interpreter, /usr/bin/python3 (the one apt's python3-*
# packages serve): the extension cefm._cefm over cefm::cefm plus the pure-Python files of
# cefm/. The build puts the package in BUILD/python/cefm, so PYTHONPATH=BUILD/python imports
# it; `cmake --install BUILD --prefix P` puts it in P/lib/python3/dist-packages/cefm, Debian's
# layout, where it finds libcefm in P/lib by a relative RPATH.

# Another python3 may come first in PATH (pyenv, a virtualenv): the default is Debian's.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the package is for")
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

set(CEFM_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Folder under the install prefix that receives the cefm package")
set(CEFM_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python)
set(CEFM_PYTHON_FILES __init__.py __init__.pyi _api.py py.typed)

# NO_EXTRAS: no link-time optimisation or stripping (the library does the work, not this
# layer); symbols stay hidden all the same.
pybind11_add_module(cefm_python MODULE NO_EXTRAS src/module.cpp)
target_link_libraries(cefm_python PRIVATE cefm::cefm cefm_options)
# From P/lib/python3/dist-packages/cefm to P/lib, wherever the prefix is moved; first the
# extension's own folder, where a wheel (setup.py) puts libcefm beside it.
file(RELATIVE_PATH CEFM_PYTHON_TO_LIB
     ${CMAKE_INSTALL_PREFIX}/${CEFM_PYTHON_INSTALL_DIR}/cefm
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR})
string(REGEX REPLACE "/$" "" CEFM_PYTHON_TO_LIB "${CEFM_PYTHON_TO_LIB}")
set_target_properties(cefm_python PROPERTIES
  OUTPUT_NAME _cefm
  LIBRARY_OUTPUT_DIRECTORY ${CEFM_PYTHON_BUILD_DIR}/cefm
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  INSTALL_RPATH "$ORIGIN;$ORIGIN/${CEFM_PYTHON_TO_LIB}")

# The pure-Python files beside the extension in the build tree.
set(copied)
foreach(f ${CEFM_PYTHON_FILES})
  add_custom_command(OUTPUT ${CEFM_PYTHON_BUILD_DIR}/cefm/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different
                             ${CMAKE_CURRENT_SOURCE_DIR}/cefm/${f} ${CEFM_PYTHON_BUILD_DIR}/cefm/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cefm/${f}
                     COMMENT "Copying cefm/${f} into the build tree's package")
  list(APPEND copied ${CEFM_PYTHON_BUILD_DIR}/cefm/${f})
endforeach()
# The Blender add-on (cefm_blender/) beside the package, so PYTHONPATH=BUILD/python also
# imports it (its tests do, in and outside Blender).
set(CEFM_BLENDER_FILES __init__.py blend.py labels.py locate.py operators.py ui.py)
foreach(f ${CEFM_BLENDER_FILES})
  add_custom_command(OUTPUT ${CEFM_PYTHON_BUILD_DIR}/cefm_blender/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different
                             ${CMAKE_CURRENT_SOURCE_DIR}/cefm_blender/${f}
                             ${CEFM_PYTHON_BUILD_DIR}/cefm_blender/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cefm_blender/${f}
                     COMMENT "Copying cefm_blender/${f} into the build tree")
  list(APPEND copied ${CEFM_PYTHON_BUILD_DIR}/cefm_blender/${f})
endforeach()
add_custom_target(cefm_python_files ALL DEPENDS ${copied})
add_dependencies(cefm_python cefm_python_files)

install(TARGETS cefm_python LIBRARY DESTINATION ${CEFM_PYTHON_INSTALL_DIR}/cefm
        COMPONENT python)
list(TRANSFORM CEFM_PYTHON_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/cefm/ OUTPUT_VARIABLE sources)
install(FILES ${sources} DESTINATION ${CEFM_PYTHON_INSTALL_DIR}/cefm COMPONENT python)

# The add-on: P/share/cefm/blender/cefm_blender/, with install_paths.py naming the folder the
# cefm package went to (so a copy installed elsewhere by Blender still finds it), and
# cefm_blender.zip of the same files for Preferences > Add-ons > Install.
set(CEFM_BLENDER_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/cefm/blender)
# The Debian package (cmake/cefmPackage.cmake) names both.
set(CEFM_BLENDER_INSTALL_DIR ${CEFM_BLENDER_INSTALL_DIR} PARENT_SCOPE)
set(CEFM_PYTHON_VERSION ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR} PARENT_SCOPE)
list(TRANSFORM CEFM_BLENDER_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/cefm_blender/
     OUTPUT_VARIABLE blender_sources)
install(FILES ${blender_sources} DESTINATION ${CEFM_BLENDER_INSTALL_DIR}/cefm_blender
        COMPONENT blender)
install(CODE "
  set(prefix \"\${CMAKE_INSTALL_PREFIX}\")
  set(root \"\$ENV{DESTDIR}\${prefix}/${CEFM_BLENDER_INSTALL_DIR}\")
  file(WRITE \"\${root}/cefm_blender/install_paths.py\"
       \"# Written by cmake --install: where the cefm package was installed.\\n\"
       \"PYTHON_DIR = r'\${prefix}/${CEFM_PYTHON_INSTALL_DIR}'\\n\")
  file(REMOVE \"\${root}/cefm_blender.zip\")
  execute_process(COMMAND \"${CMAKE_COMMAND}\" -E tar cf cefm_blender.zip --format=zip
                          cefm_blender
                  WORKING_DIRECTORY \"\${root}\" RESULT_VARIABLE failed)
  if(failed)
    message(FATAL_ERROR \"could not write \${root}/cefm_blender.zip\")
  endif()
  message(STATUS \"Installing: \${root}/cefm_blender.zip\")
" COMPONENT blender)

if(CEFM_BUILD_TESTS)
  set(env PYTHONPATH=${CEFM_PYTHON_BUILD_DIR} PYTHONDONTWRITEBYTECODE=1
          CEFM_DATA_DIR=${CEFM_DATA_DIR} CEFM_BINARY_DIR=${PROJECT_BINARY_DIR})
  # The package's pytest suite (tests/python); any failure fails the CTest test.
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python_tests PROPERTIES LABELS python TIMEOUT 1200 ENVIRONMENT "${env}")

  # Every example runs as it is documented, in a scratch folder of the build tree.
  set(examples_out ${PROJECT_BINARY_DIR}/python_examples)
  file(MAKE_DIRECTORY ${examples_out})
  function(cefm_python_example name)
    add_test(NAME python_example_${name}
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/${name}.py ${ARGN}
             WORKING_DIRECTORY ${examples_out})
    set_tests_properties(python_example_${name} PROPERTIES LABELS python TIMEOUT 600
                         ENVIRONMENT "${env}")
  endfunction()
  # On the PSB meshes when the data folder is there (CI has it), else on the examples' own
  # shapes and the repository's cube.
  set(psb ${CEFM_DATA_DIR}/psb/off)
  if(EXISTS ${psb}/1.off)
    set(mesh ${psb}/1.off)
    set(folder ${psb})
  else()
    set(mesh ${PROJECT_SOURCE_DIR}/tests/bad_inputs/cube_quads.off)
    set(folder ${examples_out}/meshes)
    file(COPY ${mesh} ${PROJECT_SOURCE_DIR}/tests/bad_inputs/glb_triangle_ok.glb
         DESTINATION ${folder})
  endif()
  cefm_python_example(segment_arrays)
  cefm_python_example(coloured_ply ${mesh} coloured.ply)
  cefm_python_example(batch_folder ${folder} batch_out --format seg,ply,json --threads 2)
  cefm_python_example(meshio_roundtrip ${mesh} meshio.vtu)
endif()
