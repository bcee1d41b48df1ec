travd_test(label SOURCES test_labeller.cpp test_neighbourhood.cpp test_drop_edges.cpp DEPS travd_label)
