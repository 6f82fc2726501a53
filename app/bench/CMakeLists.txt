# cotilt-bench: one executable, one source file per subcommand.
add_executable(cotilt-bench
  bench_main.cpp
)
target_include_directories(cotilt-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(cotilt-bench PRIVATE COTILT_RESOURCES_DIR="${CMAKE_SOURCE_DIR}/resources")
