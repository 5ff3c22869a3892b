# `cmake --install BUILD --prefix P`: the public headers in P/include/cefm, libcefm in P/lib,
# the `cefm` executable in P/bin and the CMake package in P/lib/cmake/cefm (cefmConfig.cmake,
# its version file and the exported target cefm::cefm).
# Components, for `cmake --install BUILD --component C`: runtime (libcefm.so.X.Y and its
# SONAME link), development (headers, the libcefm.so link, the CMake package), cli (the
# executable and its man page), python and blender (python/CMakeLists.txt). The wheel
# (setup.py) installs runtime and python only.
include(CMakePackageConfigHelpers)

set(CEFM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/cefm)

install(TARGETS cefm_lib EXPORT cefmTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime
                NAMELINK_COMPONENT development
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/cefm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT development FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/include/cefm/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cefm COMPONENT development)

# The command line finds libcefm beside it, wherever the prefix is moved.
set_target_properties(cefm PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS cefm RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
# Its man page, cefm(1), made by help2man from the executable's --help texts
# (cmake/cefmManPage.cmake, docs/cefm.h2m). Without help2man there is none.
find_program(CEFM_HELP2MAN help2man)
if(CEFM_HELP2MAN)
  set(CEFM_MAN_PAGE ${PROJECT_BINARY_DIR}/man/cefm.1.gz)
  file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/man)
  add_custom_command(OUTPUT ${CEFM_MAN_PAGE}
                     COMMAND ${CMAKE_COMMAND} -DCEFM=$<TARGET_FILE:cefm> -DHELP2MAN=${CEFM_HELP2MAN}
                             -DINCLUDE=${PROJECT_SOURCE_DIR}/docs/cefm.h2m -DOUTPUT=${CEFM_MAN_PAGE}
                             -P ${PROJECT_SOURCE_DIR}/cmake/cefmManPage.cmake
                     DEPENDS cefm ${PROJECT_SOURCE_DIR}/docs/cefm.h2m
                             ${PROJECT_SOURCE_DIR}/cmake/cefmManPage.cmake
                     COMMENT "Writing the man page cefm(1)" VERBATIM)
  add_custom_target(cefm_man_page ALL DEPENDS ${CEFM_MAN_PAGE})
  install(FILES ${CEFM_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT cli)
else()
  message(STATUS "cefm: help2man not found, so no man page (Debian package help2man)")
endif()

install(EXPORT cefmTargets NAMESPACE cefm:: DESTINATION ${CEFM_INSTALL_CMAKEDIR}
        COMPONENT development)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cefmConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cefmConfig.cmake
                              INSTALL_DESTINATION ${CEFM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cefmConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cefmConfig.cmake ${PROJECT_BINARY_DIR}/cefmConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/cefmStb.cmake
        DESTINATION ${CEFM_INSTALL_CMAKEDIR} COMPONENT development)
