# One folder of QtTest suites per module, added as each module exists.
foreach(module IN LISTS COTILT_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(checks)
# The Debian package, built, installed, run and removed (root only; it holds the GUI).
if(COTILT_BUILD_GUI)
  add_subdirectory(package)
endif()
