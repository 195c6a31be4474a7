# powderdem_scene: scene files (Protobuf JSON of v1::Scene) -> validated SimulationConfig; field
# paths for overrides and mid-run parameter changes; the bundled scenes.
add_library(powderdem_scene
  src/bundled.cpp
  src/defaults.cpp
  src/field_path.cpp
  src/json.cpp
  src/resolve.cpp
  src/shapes.cpp
)
target_include_directories(powderdem_scene
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(powderdem_scene PUBLIC powderdem_engine powderdem_proto protobuf::libprotobuf)
target_compile_definitions(powderdem_scene PRIVATE
  POWDERDEM_SOURCE_SCENE_DIR="${PROJECT_SOURCE_DIR}/scenes"
  POWDERDEM_SOURCE_SHAPE_DIR="${PROJECT_SOURCE_DIR}/shapes")
powderdem_warnings(powderdem_scene)
