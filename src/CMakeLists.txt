# Stage libraries, lowest first; each links only what sits below it.
#   core <- normals, grid <- label <- fuse <- pipeline
#   core <- io(png) ; fuse <- io(map files), shm, udp ; io <- acquire ; core <- kinect
#   core <- service (systemd notify), status (diagnostics socket)
#   core <- odometry (depth ICP), eval (trajectory scores)
#   all <- config <- app
add_subdirectory(core)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/rt/CMakeLists.txt)
  add_subdirectory(rt)
endif()
add_subdirectory(service)
add_subdirectory(status)
add_subdirectory(normals)
add_subdirectory(grid)
add_subdirectory(label)
add_subdirectory(fuse)
add_subdirectory(shm)
add_subdirectory(udp)
add_subdirectory(io)
add_subdirectory(acquire)
add_subdirectory(kinect)
add_subdirectory(config)
add_subdirectory(pipeline)
add_subdirectory(odometry)
# Real Kinect data for the odometry's test and benchmark (TUM freiburg1_xyz,
# beside the clone in ../shared; never copied in). Both skip when it is absent.
set(TRAVD_FR1_XYZ_DIR "${PROJECT_SOURCE_DIR}/../shared/data/tum_fr1_xyz" CACHE PATH
    "TUM freiburg1_xyz sequence for the odometry test and benchmark (skipped when absent)")
add_subdirectory(eval)
foreach(optional pose daemon)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${optional}/CMakeLists.txt)
    add_subdirectory(${optional})
  endif()
endforeach()
add_subdirectory(app)
