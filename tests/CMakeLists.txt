# Test labels: unit (kernels and small pieces, each well under a second), validation (physics
# against analytic or independent solutions), integration (the real binaries driven from outside),
# slow (long validation runs, opt-in: ctest -L slow). Plain `ctest` runs everything but `slow`
# when configured through scripts/dev; see README.
include(GoogleTest)

add_library(powderdem_test_support INTERFACE)
target_include_directories(powderdem_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(powderdem_test_support INTERFACE GTest::gtest GTest::gtest_main)

# ctest runs tests side by side (-j): each test stays on one thread unless it asks for more
# (Simulation::set_threads), so that thread teams do not contend for the cores.
set(powderdem_test_environment "OMP_NUM_THREADS=1")

# powderdem_add_gtest(<name> LABELS <label> SOURCES <file>... [LIBS <target>...]): one label, since
# gtest_discover_tests splits a list-valued property.
function(powderdem_add_gtest name)
  cmake_parse_arguments(ARG "" "" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE powderdem_test_support ${ARG_LIBS})
  powderdem_warnings(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" ENVIRONMENT "${powderdem_test_environment}"
    DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/* ${CMAKE_CURRENT_SOURCE_DIR}/validation ${CMAKE_CURRENT_SOURCE_DIR}/regression
  ${CMAKE_CURRENT_SOURCE_DIR}/integration)
foreach(dir ${test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
