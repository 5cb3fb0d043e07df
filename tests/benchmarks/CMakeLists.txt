# Whole-run benchmarks (the hot pieces have their own benchmarks beside their plugins' tests).
slvnav_add_benchmark(bench_engine SOURCES bench_engine.cpp LIBRARIES slvnav::engine Boost::filesystem)
if(TARGET bench_engine)
  target_compile_definitions(bench_engine PRIVATE SLVNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
endif()
