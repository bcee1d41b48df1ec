# The fakenect shim ships with libfreenect-dev; the source tests re-run
# test_kinect_source under it (see test_kinect_source.cpp).
pkg_get_variable(TRAVD_FREENECT_LIBDIR libfreenect libdir)
set(TRAVD_FAKENECT_DIR ${TRAVD_FREENECT_LIBDIR}/fakenect)
if(NOT EXISTS ${TRAVD_FAKENECT_DIR}/libfreenect.so.0.5)
  message(FATAL_ERROR "fakenect shim not found in ${TRAVD_FAKENECT_DIR} (package libfreenect-dev)")
endif()
travd_test(kinect SOURCES test_kinect_depth.cpp test_fakenect_dump.cpp test_kinect_calibration.cpp
  DEPS travd_kinect travd_acquire travd_config)
target_compile_definitions(test_kinect PRIVATE TRAVD_TUM_FR1_XYZ_DIR="${TRAVD_TUM_FR1_XYZ_DIR}")
travd_test(kinect_source SOURCES test_kinect_source.cpp DEPS travd_kinect LABELS kinect)
target_compile_definitions(test_kinect_source PRIVATE TRAVD_FAKENECT_DIR="${TRAVD_FAKENECT_DIR}")
