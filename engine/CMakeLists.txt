# powderdem_engine: the physics. Eigen only: no protobuf, ZeroMQ or HDF5 in here.
add_library(powderdem_engine
  src/contact/collision.cpp
  src/core/chunk_balance.cpp
  src/core/parallel.cpp
  src/core/thread_team.cpp
  src/contact/material_pairs.cpp
  src/insertion/cancellation.cpp
  src/insertion/estimates.cpp
  src/insertion/insertion.cpp
  src/neighbor/cell_list.cpp
  src/pipeline/contact_forces.cpp
  src/pipeline/contact_lists.cpp
  src/pipeline/heat.cpp
  src/pipeline/phases.cpp
  src/pipeline/reductions.cpp
  src/pipeline/simulation.cpp
  src/pipeline/simulation_state.cpp
  src/pipeline/step.cpp
  src/pipeline/time_step.cpp
  src/shapes/distance_transform.cpp
  src/shapes/mass_properties.cpp
  src/shapes/shape_generator.cpp
  src/shapes/shape_targets.cpp
  src/shapes/triangle_mesh.cpp
  src/thermal/radiation_list.cpp
)
target_include_directories(powderdem_engine
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(Threads REQUIRED)
target_link_libraries(powderdem_engine PUBLIC Eigen3::Eigen PRIVATE OpenMP::OpenMP_CXX Threads::Threads)
powderdem_warnings(powderdem_engine)

# Internal headers, for the unit tests of the kernels and lists.
add_library(powderdem_engine_internal INTERFACE)
target_include_directories(powderdem_engine_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(powderdem_engine_internal INTERFACE powderdem_engine)

add_subdirectory(scene)  # powderdem_scene: Protobuf Scene -> SimulationConfig, validation
add_subdirectory(analysis)  # powderdem_analysis: the study's measurements, the temperature field
add_subdirectory(io)     # powderdem_io: HDF5 snapshots, series, XDMF, checkpoints
add_subdirectory(cli)    # the `powderdem` command
