# powderdem_analysis: the reference study's measurements (surface flow, blade temperature, the
# deposited layer, the binned temperature field) as pure functions of the bodies, shared by the CLI, the run files and the server.
add_library(powderdem_analysis src/spreading.cpp src/temperature_field.cpp)
target_include_directories(powderdem_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The pair search of the coordination number is the engine's own cell list.
target_link_libraries(powderdem_analysis PUBLIC powderdem_engine PRIVATE powderdem_engine_internal)
powderdem_warnings(powderdem_analysis)
