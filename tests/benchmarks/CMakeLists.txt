# Whole-run benchmarks (the hot pieces have their own benchmarks beside their plugins' tests).
slvnav_add_benchmark(bench_engine SOURCES bench_engine.cpp LIBRARIES slvnav::engine Boost::filesystem)
if(TARGET bench_engine)
  target_compile_definitions(bench_engine PRIVATE SLVNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
endif()

# Sharding and merging a Monte Carlo against one run (shard.hpp).
slvnav_add_benchmark(bench_shard SOURCES bench_shard.cpp LIBRARIES slvnav::engine Boost::filesystem)
if(TARGET bench_shard)
  target_compile_definitions(bench_shard PRIVATE SLVNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
endif()
