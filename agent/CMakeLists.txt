# agent/: Soft Actor-Critic in C++ and Eigen (float). No Qt.
add_library(cotilt_agent STATIC
  src/checkpoint_io.cpp
  src/observation_normalizer.cpp
  src/parallel_pair.cpp
  src/pendulum.cpp
  src/policy_snapshot.cpp
  src/replay_buffer.cpp
  src/rng.cpp
  src/sac_agent.cpp
  src/sac_config.cpp
  src/sac_core.cpp
)
target_include_directories(cotilt_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cotilt_agent PUBLIC Eigen3::Eigen Threads::Threads)
# Eigen runs single-threaded here; the learner's 2-thread mode is its own (ParallelPair).
target_compile_definitions(cotilt_agent PUBLIC EIGEN_DONT_PARALLELIZE)
# Eigen puts a matrix product's packing buffers on the stack up to this size and
# mallocs them beyond it; 1 MiB keeps the sb3-sized (256) products of an update
# allocation-free (about 512 KiB of stack at most, on 8 MiB thread stacks).
target_compile_definitions(cotilt_agent PUBLIC EIGEN_STACK_ALLOCATION_LIMIT=1048576)
target_compile_options(cotilt_agent PRIVATE -O3)
