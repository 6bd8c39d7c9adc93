#include "pkg/lbm/PrefetchTuning.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <type_traits>

#include <unistd.h>

#include "pkg/common/Real.hpp"
#include "pkg/lbm/FluidParameters.hpp"

namespace rockscour::lbm {
namespace {

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      const auto name = colon == std::string::npos ? colon : line.find_first_not_of(" \t", colon + 1);
      if (name != std::string::npos) return line.substr(name);
    }
  return "unknown CPU";
}

int choiceNamed(const std::string& name) {
  for (int i = 0; i < kPrefetchChoiceCount; ++i)
    if (name == kPrefetchChoices[i].name) return i;
  return -1;
}

// The remembered choices, read for every lattice that may use them and written
// back whole (a temporary file renamed over the old one: a reader never sees
// half a file; two processes writing at once may lose one entry, which costs
// only a new tuning).
std::mutex& fileMutex() {
  static std::mutex m;
  return m;
}

std::map<std::string, std::string> readChoices(const std::string& path) {
  std::map<std::string, std::string> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const auto tab = line.rfind('\t');
    if (line.empty() || line[0] == '#' || tab == std::string::npos) continue;
    const std::string choice = line.substr(tab + 1);
    if (choiceNamed(choice) >= 0) out[line.substr(0, tab)] = choice;
  }
  return out;
}

void remember(const std::string& key, const std::string& choice) {
  const std::string path = PrefetchTuner::tuningFile();
  if (path.empty()) return;  // nowhere to remember: the choice holds for this lattice only
  std::lock_guard<std::mutex> lock(fileMutex());
  auto choices = readChoices(path);
  choices[key] = choice;
  std::error_code error;  // a folder that cannot be made leaves the choice unremembered (below)
  const auto folder = std::filesystem::path(path).parent_path();
  if (!folder.empty()) std::filesystem::create_directories(folder, error);
  char host[64] = "";
  ::gethostname(host, sizeof(host) - 1);
  const std::string temporary = path + ".tmp-" + host + "-" + std::to_string(::getpid());
  bool written = false;
  {
    std::ofstream out(temporary);
    if (!out) return;  // an unwritable cache: the choice holds for this lattice only
    out << "# rockscour: fastest software prefetch plan of the CPU fluid kernel per CPU model, threads, "
           "precision, collision model and pack (pkg/lbm/PrefetchTuning.hpp); delete to tune again\n";
    for (const auto& [k, c] : choices) out << k << '\t' << c << '\n';
    written = bool(out);
  }
  if (!written || std::rename(temporary.c_str(), path.c_str()) != 0) std::remove(temporary.c_str());
}

}  // namespace

std::string PrefetchTuner::tuningFile() {
  if (const char* f = std::getenv("ROCKSCOUR_TUNING_FILE"); f && *f) return f;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/rockscour/prefetch.txt";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/rockscour/prefetch.txt";
  return "";  // no home: nothing is remembered
}

PrefetchTuner::PrefetchTuner(const std::string& setting, double populationBytes, const std::string& kernel) {
  constexpr bool onHost = std::is_same_v<Kokkos::DefaultExecutionSpace, Kokkos::DefaultHostExecutionSpace>;
  if (!kPrefetchCompiled || !onHost) {  // compiled out (ROCKSCOUR_PREFETCH=OFF, or a device): nothing to choose
    current_ = 0;
    origin_ = "compiled out";
    return;
  }
  if (setting != "auto") {
    current_ = choiceNamed(setting);
    origin_ = "set";
    return;
  }
  std::ostringstream key;
  // The candidates are part of the key: a choice made among fewer plans (an
  // older version) is not reused, the grid tunes again among all of them.
  key << cpuModel() << " | threads " << Kokkos::DefaultExecutionSpace::concurrency() << " | real "
      << sizeof(Real) << " B | " << kernel << " | of " << kPrefetchChoiceCount << " plans";
  key_ = key.str();
  {
    std::lock_guard<std::mutex> lock(fileMutex());
    const std::string path = tuningFile();
    const auto remembered = path.empty() ? std::map<std::string, std::string>{} : readChoices(path);
    if (auto it = remembered.find(key_); it != remembered.end()) {
      current_ = choiceNamed(it->second);
      origin_ = "remembered";
      return;
    }
  }
  if (populationBytes < kPrefetchTuneMinBytes) return;  // untuned: the default plan
  tuning_ = true;
  origin_ = "tuning";
  warmUp_ = kWarmUp;
  best_.assign(kPrefetchChoiceCount, std::numeric_limits<double>::infinity());
  current_ = 0;
}

void PrefetchTuner::stepped(double seconds) {
  if (!tuning_) return;
  if (warmUp_ > 0) {
    --warmUp_;
    return;
  }
  if (seconds < best_[current_]) best_[current_] = seconds;
  ++trial_;
  if (trial_ < kRounds * kPrefetchChoiceCount) {
    current_ = trial_ % kPrefetchChoiceCount;
    return;
  }
  tuning_ = false;
  int fastest = 0;
  for (int i = 0; i < kPrefetchChoiceCount; ++i) {
    trials_[kPrefetchChoices[i].name] = best_[i];
    if (best_[i] < best_[fastest]) fastest = i;
  }
  current_ = fastest;
  origin_ = "tuned";
  remember(key_, kPrefetchChoices[fastest].name);
}

}  // namespace rockscour::lbm
