# app/: no widgets. The experiment engine, partners, control loop, storage,
# CSV, statistics and the executables cotilt-run and cotilt-bench.
add_subdirectory(bench)
