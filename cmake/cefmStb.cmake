# stb (PNG writing and reading, caption font): Debian's libstb-dev ships the headers in
# include/stb and the implementations compiled into libstb. Defines one imported target,
# stb::stb, unless it exists. Used by the build and by the installed package of a static
# libcefm.
if(NOT TARGET stb::stb)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(STB QUIET IMPORTED_TARGET stb)
  endif()
  if(TARGET PkgConfig::STB)
    add_library(stb::stb INTERFACE IMPORTED)
    target_link_libraries(stb::stb INTERFACE PkgConfig::STB)
  else()
    find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)
    find_library(STB_LIBRARY NAMES stb REQUIRED)
    add_library(stb::stb UNKNOWN IMPORTED)
    set_target_properties(stb::stb PROPERTIES IMPORTED_LOCATION "${STB_LIBRARY}"
                          INTERFACE_INCLUDE_DIRECTORIES "${STB_INCLUDE_DIR}")
  endif()
endif()
