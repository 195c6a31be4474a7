# Benchmarks print figures; they never fail on speed. Results: docs/benchmarks.md.
if(TARGET powderdem_scene)
  add_executable(bench_settle bench_settle.cpp)
  target_link_libraries(bench_settle PRIVATE powderdem_scene)
  powderdem_warnings(bench_settle)
endif()
add_executable(bench_clump_count bench_clump_count.cpp)
target_link_libraries(bench_clump_count PRIVATE powderdem_engine)
powderdem_warnings(bench_clump_count)
add_executable(bench_neighbor bench_neighbor.cpp)
target_link_libraries(bench_neighbor PRIVATE powderdem_engine_internal benchmark::benchmark)
powderdem_warnings(bench_neighbor)
add_subdirectory(server)  # bench_server
