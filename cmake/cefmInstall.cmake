# `cmake --install BUILD --prefix P`: the public headers in P/include/cefm, libcefm in P/lib,
# the `cefm` executable in P/bin and the CMake package in P/lib/cmake/cefm (cefmConfig.cmake,
# its version file and the exported target cefm::cefm).
include(CMakePackageConfigHelpers)

set(CEFM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/cefm)

install(TARGETS cefm_lib EXPORT cefmTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/cefm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/include/cefm/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cefm)

# The command line finds libcefm beside it, wherever the prefix is moved.
set_target_properties(cefm PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS cefm RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(EXPORT cefmTargets NAMESPACE cefm:: DESTINATION ${CEFM_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cefmConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cefmConfig.cmake
                              INSTALL_DESTINATION ${CEFM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cefmConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cefmConfig.cmake ${PROJECT_BINARY_DIR}/cefmConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/cefmStb.cmake
        DESTINATION ${CEFM_INSTALL_CMAKEDIR})
