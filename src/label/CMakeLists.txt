travd_stage(label SOURCES labeller.cpp drop_edges.cpp drop_edges_screen_avx2.cpp DEPS travd_grid)
# As for the grid's keys: only the screen's kernel is built for AVX2 and
# chosen at run time.
set_source_files_properties(drop_edges_screen_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
