travd_stage(io SOURCES png.cpp map_files.cpp map_score.cpp map_picture.cpp raster_draw.cpp bitmap_font.cpp height_png.cpp DEPS travd_fuse PkgConfig::PNG)
