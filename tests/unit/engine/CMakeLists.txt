powderdem_add_gtest(engine_tests LABELS unit
  SOURCES removal_test.cpp guards_test.cpp contact_law_selection_test.cpp wall_load_test.cpp
          spatial_sort_test.cpp thread_count_test.cpp clump_shape_test.cpp
          clump_dynamics_test.cpp clump_insertion_test.cpp shape_generator_test.cpp
          heat_transfer_test.cpp stability_guards_test.cpp phases_test.cpp thread_team_test.cpp
          sphere_chunks_test.cpp contact_pass_test.cpp chunk_balance_test.cpp reductions_test.cpp
  LIBS powderdem_engine_internal)
