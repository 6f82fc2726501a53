# Run at build time (cmake -P) after cmake/GitRevision.cmake: the Debian package's
# version and changelog for the revision this build is made from.
#   -DREVISION_HEADER=  the generated cotilt_git_revision.h
#   -DVERSION=          the project's version (0.1.0)
#   -DSOURCE_DIR=       the source tree (for the commit's date)
#   -DTEMPLATE=         packaging/changelog.in
#   -DMAINTAINER=       "Name <address>" of the changelog entry
#   -DOUT_DIR=          where package-version.txt and changelog.gz go
# The package version is VERSION+git.<revision> ("-dirty" becomes ".dirty": a
# hyphen would start a Debian revision), e.g. 0.1.0+git.c18462b0a1b2.
file(STRINGS "${REVISION_HEADER}" line REGEX "COTILT_GIT_REVISION")
string(REGEX REPLACE ".*COTILT_GIT_REVISION \"([^\"]*)\".*" "\\1" revision "${line}")
string(REPLACE "-" "." revision_deb "${revision}")
set(package_version "${VERSION}+git.${revision_deb}")

# The date of the commit (RFC 2822, as dpkg wants it), so the same revision gives
# the same changelog; the build's time outside a git checkout.
execute_process(COMMAND git -C "${SOURCE_DIR}" log -1 --format=%aD
  OUTPUT_VARIABLE date OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR date STREQUAL "")
  string(TIMESTAMP date "%a, %d %b %Y %H:%M:%S +0000" UTC)
endif()

set(PACKAGE_VERSION "${package_version}")
set(REVISION "${revision}")
set(DATE "${date}")
configure_file("${TEMPLATE}" "${OUT_DIR}/changelog" @ONLY) # touched only when it changes
if(NOT EXISTS "${OUT_DIR}/changelog.gz" OR "${OUT_DIR}/changelog" IS_NEWER_THAN "${OUT_DIR}/changelog.gz")
  # gzip -9n: best compression, no name or time stamp in the header (Debian policy).
  execute_process(COMMAND gzip -9nkf "${OUT_DIR}/changelog" RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "gzip -9n ${OUT_DIR}/changelog failed (${rc})")
  endif()
endif()
set(old "")
if(EXISTS "${OUT_DIR}/package-version.txt")
  file(READ "${OUT_DIR}/package-version.txt" old)
endif()
if(NOT old STREQUAL "${package_version}\n")
  file(WRITE "${OUT_DIR}/package-version.txt" "${package_version}\n")
endif()
