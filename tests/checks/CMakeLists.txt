# Checks over the sources themselves (scripts/check_sources.py): formatting with
# the root .clang-format, and the size limits of functions and files.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME check_format
  COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/scripts/check_sources.py format)
add_test(NAME check_source_sizes
  COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/scripts/check_sources.py sizes)
set_tests_properties(check_format check_source_sizes PROPERTIES TIMEOUT 120)
