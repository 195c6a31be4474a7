powderdem_add_gtest(server_unit_tests LABELS unit
  SOURCES connection_file_test.cpp conversions_test.cpp core_share_test.cpp curve_auth_test.cpp
          envelope_test.cpp mailbox_test.cpp particle_selection_test.cpp peer_ledger_test.cpp
          server_config_test.cpp
          status_test.cpp stream_test.cpp temperature_grid_test.cpp validation_test.cpp
  LIBS powderdem_server_internal)

# Starts the real binaries; every test stops the server it started.
powderdem_add_gtest(server_integration_tests LABELS integration
  SOURCES server_integration_test.cpp
  LIBS powderdem_proto cppzmq)
target_compile_definitions(server_integration_tests PRIVATE
  POWDERDEMD="$<TARGET_FILE:powderdemd>" MINIMAL_CLIENT="$<TARGET_FILE:powderdem_minimal_client>")
add_dependencies(server_integration_tests powderdemd powderdem_minimal_client)
