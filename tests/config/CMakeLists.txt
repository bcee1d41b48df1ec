travd_test(config SOURCES test_config.cpp test_config_table.cpp DEPS travd_config)
# The shipped config files are checked in place, wherever the tree is built.
target_compile_definitions(test_config PRIVATE TRAVD_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
