# The Debian package: `cmake --build BUILD --target package` or `cd BUILD && cpack -G DEB` writes
# BUILD/cefm_<version>_<arch>.deb with everything `cmake --install` puts in a prefix, the prefix
# being /usr: libcefm, its headers and CMake package, the `cefm` executable and its man page,
# the Python package for Debian's python3 (/usr/lib/python3/dist-packages/cefm) and the
# Blender add-on (/usr/share/cefm/blender, linked into Debian's Blender's add-on folder).
# Depends comes from dpkg-shlibdeps (dpkg-dev) over every ELF file in the package, plus what
# no shared library names: python3 of the version the extension was built for, and numpy.

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME cefm)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "cefm developers <cefm-developers@invalid>" CACHE STRING
    "Maintainer field of the Debian package (Name <address>)")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "segment triangle meshes into meaningful parts (CEFM)")
# The long description, in lines short enough for `apt show`.
string(CONCAT CPACK_PACKAGE_DESCRIPTION
  "cefm splits triangle meshes into meaningful parts with the CEFM method\n"
  "(convexity estimation and fast marching, GRAPP 2015), then cuts along\n"
  "concave creases and merges parts that meet without one. It reads OFF, OBJ,\n"
  "PLY, STL, glTF and GLB files.\n"
  "\n"
  "This package holds the command-line tool cefm, the shared library libcefm\n"
  "with its C++ headers and CMake package (find_package(cefm)), the Python 3\n"
  "module cefm (numpy arrays) and the Blender add-on cefm_blender.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SUGGESTS blender)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# A shlibs file, so that packages built against libcefm get `cefm (>= version)` from their own
# dpkg-shlibdeps. Written here rather than by CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS, which
# would also look for a SONAME in the Python extension (a module has none) and warn.
if(BUILD_SHARED_LIBS)
  file(WRITE ${PROJECT_BINARY_DIR}/deb/shlibs
       "libcefm ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR} cefm (>= ${PROJECT_VERSION})\n")
  list(APPEND CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_BINARY_DIR}/deb/shlibs)
endif()

set(CEFM_DEB_PYTHON_DIR ${CPACK_PACKAGING_INSTALL_PREFIX}/${CEFM_PYTHON_INSTALL_DIR})
set(CEFM_DEB_BLENDER_DIR ${CPACK_PACKAGING_INSTALL_PREFIX}/${CEFM_BLENDER_INSTALL_DIR})
if(CEFM_PYTHON_PACKAGE)
  # The extension is cpython-3.X's: Debian spells that python3 (>= 3.X~), python3 (<< 3.X+1).
  # numpy is imported, not linked (pybind11 reaches it through Python), so no shared library
  # tells dpkg-shlibdeps about it.
  string(REPLACE "." ";" version "${CEFM_PYTHON_VERSION}")
  list(GET version 0 major)
  list(GET version 1 minor)
  math(EXPR next "${minor} + 1")
  set(CPACK_DEBIAN_PACKAGE_DEPENDS
      "python3 (>= ${major}.${minor}~), python3 (<< ${major}.${next}), python3-numpy")
  # Maintainer scripts: byte-compile on configure, remove every __pycache__ before removal.
  foreach(script postinst prerm)
    configure_file(${PROJECT_SOURCE_DIR}/cmake/deb/${script}.in
                   ${PROJECT_BINARY_DIR}/deb/${script} @ONLY
                   FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                    WORLD_READ WORLD_EXECUTE)
  endforeach()
  list(APPEND CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_BINARY_DIR}/deb/postinst
                                                ${PROJECT_BINARY_DIR}/deb/prerm)
  # Debian's Blender looks for system add-ons in /usr/share/blender/scripts/addons only
  # (addon_utils.paths()): the package links the add-on there, so it is listed in Preferences >
  # Add-ons with no zip to install. Run on the staging tree (cmake/deb/blender_link.cmake).
  set(CPACK_CEFM_BLENDER_LINK share/blender/scripts/addons/cefm_blender)
  get_filename_component(addons ${CPACK_PACKAGING_INSTALL_PREFIX}/${CPACK_CEFM_BLENDER_LINK}
                         DIRECTORY)
  file(RELATIVE_PATH CPACK_CEFM_BLENDER_TARGET ${addons} ${CEFM_DEB_BLENDER_DIR}/cefm_blender)
  set(CPACK_PRE_BUILD_SCRIPTS ${PROJECT_SOURCE_DIR}/cmake/deb/blender_link.cmake)
endif()

include(CPack)
