#include "kinect/fakenect_dump.hpp"

#include <dlfcn.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "core/error.hpp"

namespace travd::kinect {
namespace {

constexpr std::size_t kDepthFrameBytes = 640u * 480u * 2u;
// fakenect looks for the header's newline anywhere in the file; a real header
// is ~17 bytes, so a bounded search is enough to tell a good file from a bad one.
constexpr std::size_t kHeaderSearchBytes = 4096;

}  // namespace

std::size_t validate_fakenect_dump(const std::string& dump_dir) {
  const std::string index_path = dump_dir + "/INDEX.txt";
  std::ifstream index(index_path, std::ios::binary);
  if (!index) throw InputError(index_path, "cannot open (fakenect would exit(1))");

  std::size_t depth_records = 0;
  std::string name;
  int line = 0;
  while (std::getline(index, name)) {
    ++line;
    // fakenect stops playing at the first empty line, as at end of file.
    if (name.empty()) break;
    char type = 0;
    double record_time_s = 0.0;
    unsigned timestamp = 0;
    if (std::sscanf(name.c_str(), "%c-%lf-%u", &type, &record_time_s, &timestamp) != 3) {
      throw InputError(index_path, line,
                       "'" + name + "' is not '<type>-<time s>-<timestamp>...'");
    }
    const std::string file_path = dump_dir + "/" + name;
    std::ifstream file(file_path, std::ios::binary);
    if (!file) throw InputError(index_path, line, "cannot open '" + file_path + "' (fakenect would exit(1))");
    if (type != 'd') continue;

    std::string head(kHeaderSearchBytes, '\0');
    file.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(file.gcount()));
    const std::size_t newline = head.find('\n');
    if (newline == std::string::npos) {
      throw InputError(index_path, line, "'" + name + "' has no one-line PGM header (fakenect would exit(1))");
    }
    file.clear();
    file.seekg(0, std::ios::end);
    const auto file_bytes = static_cast<std::size_t>(file.tellg());
    const std::size_t payload_bytes = file_bytes - (newline + 1);
    if (payload_bytes < kDepthFrameBytes) {
      throw InputError(index_path, line,
                       "'" + name + "' holds " + std::to_string(payload_bytes) + " depth bytes, expected " +
                           std::to_string(kDepthFrameBytes) + " (640x480 uint16)");
    }
    ++depth_records;
  }
  return depth_records;
}

bool fakenect_loaded() {
  void* symbol = dlsym(RTLD_DEFAULT, "freenect_process_events");
  Dl_info info{};
  if (symbol == nullptr || dladdr(symbol, &info) == 0 || info.dli_fname == nullptr) return false;
  return std::string(info.dli_fname).find("/fakenect/") != std::string::npos;
}

}  // namespace travd::kinect
