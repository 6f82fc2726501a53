# One folder of QtTest suites per module, added as each module exists.
foreach(module IN LISTS COTILT_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(checks)
