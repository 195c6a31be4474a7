# Benchmarks print figures; they never fail on speed. Results: docs/benchmarks.md.
if(TARGET powderdem_scene)
  add_executable(bench_settle bench_settle.cpp)
  target_link_libraries(bench_settle PRIVATE powderdem_scene powderdem_io)
  powderdem_warnings(bench_settle)
  add_executable(bench_heat bench_heat.cpp)
  target_link_libraries(bench_heat PRIVATE powderdem_scene)
  powderdem_warnings(bench_heat)
  add_executable(bench_repose bench_repose.cpp)
  target_link_libraries(bench_repose PRIVATE powderdem_scene powderdem_analysis)
  target_compile_definitions(bench_repose PRIVATE
    POWDERDEM_SOURCE_SCENE_DIR="${PROJECT_SOURCE_DIR}/scenes")
  powderdem_warnings(bench_repose)
endif()
add_executable(bench_clump_count bench_clump_count.cpp)
target_link_libraries(bench_clump_count PRIVATE powderdem_engine)
powderdem_warnings(bench_clump_count)
add_executable(bench_neighbor bench_neighbor.cpp)
target_link_libraries(bench_neighbor PRIVATE powderdem_engine_internal benchmark::benchmark)
powderdem_warnings(bench_neighbor)
add_subdirectory(server)  # bench_server
# The integrator's stable limit in steps per contact (docs/physics.md, "Time step").
add_executable(bench_stable_step bench_stable_step.cpp)
target_link_libraries(bench_stable_step PRIVATE powderdem_engine)
target_include_directories(bench_stable_step PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
powderdem_warnings(bench_stable_step)
# The cost of moving data between two cores: the probe for the two-thread figures.
add_executable(bench_cross_core bench_cross_core.cpp)
target_link_libraries(bench_cross_core PRIVATE powderdem_engine_internal)
powderdem_warnings(bench_cross_core)
# What N threads of the team reach where the work divides exactly: the ceiling for those figures.
add_executable(bench_team_ceiling bench_team_ceiling.cpp)
target_link_libraries(bench_team_ceiling PRIVATE powderdem_engine_internal)
powderdem_warnings(bench_team_ceiling)
