travd_test(label SOURCES test_labeller.cpp DEPS travd_label)
