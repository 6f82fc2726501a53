# cotilt_install_program(<target>)
# Installs a program into <prefix>/bin (the package's /usr/bin) and registers
# version_<target>: `<target> --version` exits 0 and prints
# "<target> <project version> [<instruction set>] (git <revision>)" with the
# revision this build was made from (base/'s generated header), checked by
# cmake/CheckVersion.cmake.
include(GNUInstallDirs)

function(cotilt_install_program target)
  install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  add_test(NAME version_${target}
    COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${target}> -DNAME=${target}
      -DVERSION=${PROJECT_VERSION} -DISA=${COTILT_ISA_RESOLVED}
      -DREVISION_HEADER=${COTILT_REVISION_HEADER}
      -P ${CMAKE_SOURCE_DIR}/cmake/CheckVersion.cmake)
  set_tests_properties(version_${target} PROPERTIES
    ENVIRONMENT "QT_QPA_PLATFORM=offscreen" TIMEOUT 30)
endfunction()
