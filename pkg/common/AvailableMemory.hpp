#pragma once
// Host memory a new allocation can have now [bytes]: Linux's MemAvailable
// (free plus reclaimable cache), else the free physical pages, and at most the
// room under the process's cgroup v2 limit (containers); 0 when unknown.
// Large grids are checked against it before they are allocated: with
// overcommit an allocation too big "succeeds" and the process is killed later.
#include <cstdint>
#include <string>

namespace rockscour {

std::uint64_t availableMemoryBytes();

// "1.5 GiB"-style text of a byte count.
std::string bytesText(double bytes);

}  // namespace rockscour
