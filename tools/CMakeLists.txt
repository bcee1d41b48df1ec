add_subdirectory(sim)
add_subdirectory(canimu)
add_subdirectory(travd-shm-read)
add_subdirectory(travd-udp-recv)
