# Field-diagnostics status socket (see status_server.hpp).
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
travd_stage(status SOURCES status_server.cpp DEPS travd_core nlohmann_json::nlohmann_json Threads::Threads)
