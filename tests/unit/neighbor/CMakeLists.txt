powderdem_add_gtest(neighbor_tests LABELS unit
  SOURCES pair_search_test.cpp periodic_box_test.cpp
  LIBS powderdem_engine_internal)
