add_subdirectory(cpp)  # powderdem_minimal_client

# The Python package's own build glue, should it ever need any, belongs to clients/python.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
