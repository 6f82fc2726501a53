# cotilt-bench: one executable, one source file per subcommand.
add_executable(cotilt-bench
  bench_main.cpp
)
target_include_directories(cotilt-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Every figure is stated with the instruction set it was built for (COTILT_ISA).
target_compile_definitions(cotilt-bench PRIVATE COTILT_ISA_BUILD="${COTILT_ISA_RESOLVED}")
cotilt_install_program(cotilt-bench)

# The learner's benchmarks (sac, learn-pendulum).
target_sources(cotilt-bench PRIVATE bench_sac.cpp bench_learn_pendulum.cpp)
target_link_libraries(cotilt-bench PRIVATE cotilt_agent)

# The tray's benchmark and layout check (sim).
target_sources(cotilt-bench PRIVATE bench_sim.cpp)
target_link_libraries(cotilt-bench PRIVATE cotilt_sim)

# The engine's benchmarks (study, loop).
target_sources(cotilt-bench PRIVATE bench_session.cpp bench_study.cpp bench_loop.cpp bench_layouts.cpp
  bench_robustness.cpp bench_studydb.cpp bench_transfer.cpp)
target_link_libraries(cotilt-bench PRIVATE cotilt_app)

# cotilt-sweep's figures (plan, merge, run -j 2 against -j 1); runs cotilt-run beside it.
target_sources(cotilt-bench PRIVATE bench_sweep.cpp)
target_link_libraries(cotilt-bench PRIVATE cotilt_sweep)
add_dependencies(cotilt-bench cotilt-run)
