# Turns a file into C++: `cmake -DINPUT=FILE -DOUTPUT=FILE.cpp -DNAME=ident -P cefmEmbed.cmake`
# writes FILE.cpp defining `std::string_view cefm::embedded::NAME()`, the file's bytes (empty
# when INPUT is empty or missing). app/CMakeLists.txt runs it at build time for the pages'
# scripts and styles and for three.js, so the installed `cefm` needs none of those files.
if(NOT NAME OR NOT OUTPUT)
  message(FATAL_ERROR "cefmEmbed.cmake: NAME and OUTPUT are required")
endif()
set(size 0)
set(body "0x00")
if(INPUT AND EXISTS "${INPUT}")
  file(READ "${INPUT}" hex HEX)
  string(LENGTH "${hex}" digits)
  math(EXPR size "${digits} / 2")
  if(size GREATER 0)
    # 16 bytes a line, then each byte as 0x.. (the pairs stay aligned across the breaks).
    string(REGEX REPLACE "(................................)" "\\1\n" body "${hex}")
    string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," body "${body}")
    string(APPEND body "0x00")
  endif()
endif()
file(WRITE "${OUTPUT}.tmp"
     "// Generated at build time by cmake/cefmEmbed.cmake from ${INPUT}\n"
     "#include <string_view>\n\n"
     "namespace cefm::embedded {\nnamespace {\n"
     "const unsigned char kBytes[] = {\n${body}};\n"
     "}  // namespace\n\n"
     "std::string_view ${NAME}() {\n"
     "  return {reinterpret_cast<const char*>(kBytes), ${size}};\n}\n\n"
     "}  // namespace cefm::embedded\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
