# powderdem_proto: C++ for every .proto here, plus Python modules (for clients and tests) written
# by the same protoc into ${POWDERDEM_PYTHON_PROTO_DIR}.
file(GLOB POWDERDEM_PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/powderdem/v1/*.proto)

add_library(powderdem_proto ${POWDERDEM_PROTO_FILES})
target_link_libraries(powderdem_proto PUBLIC protobuf::libprotobuf)
target_include_directories(powderdem_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET powderdem_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

set(POWDERDEM_PYTHON_PROTO_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "generated Python protobuf modules")
set(python_outputs)
foreach(proto ${POWDERDEM_PROTO_FILES})
  get_filename_component(stem ${proto} NAME_WE)
  list(APPEND python_outputs ${POWDERDEM_PYTHON_PROTO_DIR}/powderdem/v1/${stem}_pb2.py)
endforeach()
add_custom_command(
  OUTPUT ${python_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${POWDERDEM_PYTHON_PROTO_DIR}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --python_out=${POWDERDEM_PYTHON_PROTO_DIR} ${POWDERDEM_PROTO_FILES}
  DEPENDS ${POWDERDEM_PROTO_FILES}
  COMMENT "Generating Python protobuf modules")
add_custom_target(powderdem_proto_python ALL DEPENDS ${python_outputs})
