# Regression records (label regression): the final state of two bundled scenes, digested array by
# array, against records taken from the engine before a change (tests/regression/reference).
# Regenerate them only when a change of results is intended and explained:
#   POWDERDEM_REGENERATE=1 build/tests/regression/regression_tests
powderdem_add_gtest(regression_tests LABELS regression
  SOURCES state_record_test.cpp
  LIBS powderdem_scene)
target_compile_definitions(regression_tests PRIVATE
  POWDERDEM_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/reference")
