powderdem_add_gtest(powderdem_analysis_tests LABELS unit
  SOURCES spreading_analysis_test.cpp temperature_field_test.cpp
  LIBS powderdem_analysis)
