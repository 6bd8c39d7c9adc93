#include "pkg/common/AvailableMemory.hpp"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace rockscour {

namespace {

// Room left under this process's cgroup memory limit (containers; cgroup v2
// or v1), or 0 when there is none or it cannot be read.
std::uint64_t cgroupRoom() {
  std::ifstream self("/proc/self/cgroup");
  std::string line;
  std::string files[2];  // limit, usage
  while (std::getline(self, line)) {
    if (line.rfind("0::", 0) == 0 && files[0].empty()) {
      const std::string dir = "/sys/fs/cgroup" + line.substr(3);
      files[0] = dir + "/memory.max", files[1] = dir + "/memory.current";
    }
    const std::size_t at = line.find(":memory:");
    if (at != std::string::npos) {
      const std::string dir = "/sys/fs/cgroup/memory" + line.substr(at + 8);
      files[0] = dir + "/memory.limit_in_bytes", files[1] = dir + "/memory.usage_in_bytes";
    }
  }
  std::ifstream limitFile(files[0]), usageFile(files[1]);
  std::string limit;
  std::uint64_t usage = 0;
  if (files[0].empty() || !(limitFile >> limit) || limit == "max" || !(usageFile >> usage)) return 0;
  const std::uint64_t max = std::stoull(limit);  // v1 says "no limit" with a number near 2^63
  return max > usage ? max - usage : 1;
}

}  // namespace

std::uint64_t availableMemoryBytes() {
  std::uint64_t available = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string key, unit;
  std::uint64_t kib = 0;
  while (meminfo >> key >> kib >> unit)
    if (key == "MemAvailable:") {
      available = kib * 1024;
      break;
    }
  if (!available) {
    const long pages = sysconf(_SC_AVPHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    available = pages > 0 && size > 0 ? std::uint64_t(pages) * std::uint64_t(size) : 0;
  }
  const std::uint64_t room = cgroupRoom();
  return room && (!available || room < available) ? room : available;
}

std::string bytesText(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int u = 0;
  while (bytes >= 1024 && u < 5) bytes /= 1024, ++u;
  char text[32];
  std::snprintf(text, sizeof text, "%.3g %s", bytes, units[u]);
  return text;
}

}  // namespace rockscour
