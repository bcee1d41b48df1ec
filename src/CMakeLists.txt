# Stage libraries, lowest first; each links only what sits below it.
#   core <- normals, grid <- label <- fuse <- pipeline
#   core <- io(png) ; fuse <- io(map files), shm, udp ; io <- acquire ; core <- kinect
#   core <- service (systemd notify), status (diagnostics socket)
#   core <- rt (thread placement, histograms, doorbell, event log) ; udp, core <- pose
#   core <- odometry (depth ICP), eval (trajectory scores)
#   pipeline, pose <- config <- daemon <- app
add_subdirectory(core)
add_subdirectory(rt)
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
add_subdirectory(pipeline)
add_subdirectory(odometry)
add_subdirectory(eval)
add_subdirectory(pose)
add_subdirectory(config)
add_subdirectory(daemon)
add_subdirectory(app)
