# Each benchmark program is bench_<name>; results and the commands that made them are in docs/benchmarks.md.
# Guarded by target so that a subset build (SCANPAINT_MODULES) still configures.
if(TARGET scanpaint_io)
  scanpaint_add_benchmark(core SOURCES core_bench.cpp DEPS scanpaint::core scanpaint::io)
  scanpaint_add_benchmark(io SOURCES io_bench.cpp DEPS scanpaint::core scanpaint::io)
endif()
