# Live Kinect v1 depth through libfreenect (or Debian's fakenect shim).
find_package(Threads REQUIRED)
pkg_check_modules(FREENECT REQUIRED IMPORTED_TARGET libfreenect)
travd_stage(kinect SOURCES kinect_source.cpp fakenect_dump.cpp DEPS travd_core PkgConfig::FREENECT)
target_link_libraries(travd_kinect PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
