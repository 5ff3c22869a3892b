# cmake -DCEFM=<the cefm executable> -DHELP2MAN=<help2man> -DINCLUDE=<docs/cefm.h2m>
#       -DOUTPUT=<.../cefm.1.gz> -P cefmManPage.cmake
# Writes the man page cefm(1), gzipped as Debian's man pages are: help2man turns `cefm --help`
# into NAME, SYNOPSIS and OPTIONS, INCLUDE adds the description, exit status and see also, and
# a section SUBCOMMANDS holds every subcommand's own --help (and `report merge`'s), verbatim,
# so the page says what the executable it was made from says.
foreach(v CEFM HELP2MAN INCLUDE OUTPUT)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "cefmManPage.cmake: -D${v}=... is required")
  endif()
endforeach()

function(cefm_help out)
  execute_process(COMMAND ${CEFM} ${ARGN} --help OUTPUT_VARIABLE text RESULT_VARIABLE failed)
  if(failed)
    message(FATAL_ERROR "cefmManPage.cmake: `cefm ${ARGN} --help` failed: ${failed}")
  endif()
  # The usage line names the executable by the path it was run from.
  string(REPLACE "${CEFM}" "cefm" text "${text}")
  set(${out} "${text}" PARENT_SCOPE)
endfunction()

# The names in a help text's "Subcommands:" list, one a line, each indented by two spaces.
function(cefm_subcommands out text)
  string(REGEX REPLACE ".*\nSubcommands:\n" "" list "${text}")
  string(REGEX MATCHALL "(^|\n)  [a-z][a-z-]*" names "${list}")
  list(TRANSFORM names STRIP)
  set(${out} ${names} PARENT_SCOPE)
endfunction()

# Text shown as it is in roff: backslashes escaped, a leading dot or quote made literal.
function(cefm_roff_verbatim out text)
  string(REPLACE "\\" "\\e" text "${text}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" text "${text}")
  string(REGEX REPLACE "\n+$" "" text "${text}")
  set(${out} ".nf\n${text}\n.fi\n" PARENT_SCOPE)
endfunction()

cefm_help(top)
cefm_subcommands(commands "${top}")
if(NOT commands)
  message(FATAL_ERROR "cefmManPage.cmake: no subcommands in `cefm --help`")
endif()
set(section "[SUBCOMMANDS]\nEach subcommand's own options, as `cefm SUBCOMMAND --help` prints them.\n")
foreach(c ${commands})
  cefm_help(text ${c})
  cefm_roff_verbatim(body "${text}")
  string(APPEND section ".SS \"cefm ${c}\"\n${body}")
  cefm_subcommands(nested "${text}")
  foreach(n ${nested})
    cefm_help(text ${c} ${n})
    cefm_roff_verbatim(body "${text}")
    string(APPEND section ".SS \"cefm ${c} ${n}\"\n${body}")
  endforeach()
endforeach()

get_filename_component(dir "${OUTPUT}" DIRECTORY)
file(READ "${INCLUDE}" fixed)
file(WRITE "${dir}/cefm.h2m" "${fixed}\n${section}")
execute_process(COMMAND ${HELP2MAN} --no-info --no-discard-stderr
                        --name "segment triangle meshes into meaningful parts"
                        --include "${dir}/cefm.h2m" --output "${dir}/cefm.1" ${CEFM}
                RESULT_VARIABLE failed)
if(failed)
  message(FATAL_ERROR "cefmManPage.cmake: help2man failed: ${failed}")
endif()
execute_process(COMMAND gzip -9 -n -f "${dir}/cefm.1" RESULT_VARIABLE failed)
if(failed OR NOT EXISTS "${OUTPUT}")
  message(FATAL_ERROR "cefmManPage.cmake: could not write ${OUTPUT}")
endif()
