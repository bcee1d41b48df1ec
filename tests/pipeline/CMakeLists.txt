travd_test(pipeline SOURCES test_engine.cpp DEPS travd_pipeline)
target_include_directories(test_pipeline PRIVATE ${PROJECT_SOURCE_DIR}/bench)
