# Run by CPack after it staged the .deb's files (CPACK_PRE_BUILD_SCRIPTS): links the add-on
# folder /usr/share/cefm/blender/cefm_blender into Debian's Blender's system add-on folder,
# relative so that the package's tree stays self-contained. Only the .deb gets the link: a
# `cmake --install` into another prefix has no Blender of its own there.
set(stage "${CPACK_TEMPORARY_INSTALL_DIRECTORY}${CPACK_PACKAGING_INSTALL_PREFIX}")
if(NOT IS_DIRECTORY "${stage}/share/cefm/blender/cefm_blender")
  message(FATAL_ERROR "blender_link.cmake: no add-on in the staging tree ${stage}")
endif()
set(link "${stage}/${CPACK_CEFM_BLENDER_LINK}")
get_filename_component(parent "${link}" DIRECTORY)
file(MAKE_DIRECTORY "${parent}")
file(REMOVE "${link}")
file(CREATE_LINK "${CPACK_CEFM_BLENDER_TARGET}" "${link}" SYMBOLIC)
if(NOT EXISTS "${link}/__init__.py")
  message(FATAL_ERROR "blender_link.cmake: ${link} -> ${CPACK_CEFM_BLENDER_TARGET} leads nowhere")
endif()
