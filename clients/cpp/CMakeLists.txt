# An example of driving powderdemd from C++ with nothing but cppzmq and the generated protobuf.
add_executable(powderdem_minimal_client minimal_client.cpp)
target_link_libraries(powderdem_minimal_client PRIVATE powderdem_proto cppzmq)
powderdem_warnings(powderdem_minimal_client)
