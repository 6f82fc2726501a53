# Run by the version_<program> tests (cmake -P): PROGRAM --version must exit 0 and
# print exactly "NAME VERSION [ISA] (git REVISION)", ISA the instruction set the build
# resolved (COTILT_ISA), REVISION read from REVISION_HEADER (the build's
# cotilt_git_revision.h).
file(STRINGS "${REVISION_HEADER}" line REGEX "COTILT_GIT_REVISION")
string(REGEX REPLACE ".*COTILT_GIT_REVISION \"([^\"]*)\".*" "\\1" revision "${line}")
if(revision STREQUAL "")
  message(FATAL_ERROR "no COTILT_GIT_REVISION in ${REVISION_HEADER}")
endif()
execute_process(COMMAND "${PROGRAM}" --version
  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
set(expected "${NAME} ${VERSION} [${ISA}] (git ${revision})")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NAME} --version exited ${rc}: ${out}${err}")
endif()
if(NOT out STREQUAL expected)
  message(FATAL_ERROR "${NAME} --version printed\n  '${out}'\nexpected\n  '${expected}'")
endif()
message(STATUS "${out}")
