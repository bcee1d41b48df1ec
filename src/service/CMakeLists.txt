# systemd integration (sd_notify, watchdog) for `travd run`.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
travd_stage(service SOURCES sd_notify.cpp DEPS travd_core PkgConfig::SYSTEMD)
