travd_test(label SOURCES test_labeller.cpp test_neighbourhood.cpp DEPS travd_label)
