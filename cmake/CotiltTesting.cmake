# cotilt_add_test(NAME <name> SOURCES <files...> LIBS <targets...> [GL] [TIMEOUT <s>])
# Builds a QtTest executable and registers it with CTest. Widget tests run on
# the offscreen platform; GL tests (GL) need the X server test.sh provides.
function(cotilt_add_test)
  cmake_parse_arguments(T "GL" "NAME;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} Qt6::Test)
  # tests/support/: helpers shared by the suites (#include "support/...").
  target_include_directories(${T_NAME} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(${T_NAME} PRIVATE
    COTILT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    COTILT_RESOURCES_DIR="${CMAKE_SOURCE_DIR}/resources")
  set_target_properties(${T_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  if(T_GL)
    set_tests_properties(${T_NAME} PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=xcb" TIMEOUT ${T_TIMEOUT})
  else()
    set_tests_properties(${T_NAME} PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=offscreen" TIMEOUT ${T_TIMEOUT})
  endif()
endfunction()
