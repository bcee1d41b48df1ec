travd_stage(io SOURCES png.cpp map_files.cpp map_score.cpp height_png.cpp DEPS travd_fuse PkgConfig::PNG)
