# bench_server: round trips and the cost of serving queries, against an in-process Server.
add_executable(bench_server bench_server.cpp)
target_link_libraries(bench_server PRIVATE powderdem_server powderdem_proto cppzmq Threads::Threads)
target_compile_definitions(bench_server PRIVATE POWDERDEM_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
powderdem_warnings(bench_server)
