#pragma once
// Which software prefetch plan the CPU fluid kernel runs (the `prefetch`
// parameter). The best plan depends on the CPU, not on the instruction set
// alone (docs/benchmarks.md, section 1), so with 'auto' a lattice large enough
// to stream from memory times each candidate on its first steps (they are the
// run's own steps: a prefetch changes no result), keeps the fastest, and
// remembers it per CPU model, thread count, precision and collision model in
// a small text file, so later runs on that machine start with it.
#include <map>
#include <string>
#include <vector>

#include "pkg/common/Prefetch.hpp"

namespace rockscour::lbm {

struct PrefetchChoice {
  const char* name;
  StreamPrefetch plan;
};

// The candidates, in the order of the `prefetch` parameter's choices after 'auto'.
// "_nt": the same read prefetch, and streaming stores instead of the write prefetch.
inline constexpr PrefetchChoice kPrefetchChoices[] = {
    {"off", {0, false, false}},
    {"nta_512", {512, false, false}},  // non-temporal, 512 B ahead: AMD EPYC's best (docs/benchmarks.md)
    {"t0_256", {256, true, false}},
    {"t0_512", {512, true, false}},    // into every cache level: better on an Intel Xeon AVX-512
    {"nta_512_nt", {512, false, true}},
    {"t0_256_nt", {256, true, true}},
    {"t0_512_nt", {512, true, true}},
};
inline constexpr int kPrefetchChoiceCount = int(sizeof(kPrefetchChoices) / sizeof(kPrefetchChoices[0]));
// The plan of a lattice that is not tuned (small, or prefetch compiled out: then 'off').
inline constexpr int kPrefetchUntuned = 1;

// Lattices of fewer population bytes than this fit in a large last-level
// cache: the prefetch plan matters little there and their timings would not
// say which plan streams best from memory.
inline constexpr double kPrefetchTuneMinBytes = 64e6;

class PrefetchTuner {
 public:
  // `setting`: 'auto' or a candidate's name (checked by FluidLattice::validate);
  // `populationBytes`: the bytes of both population arrays; `kernel`: the
  // collision model and its pack size (part of the key).
  PrefetchTuner(const std::string& setting, double populationBytes, const std::string& kernel);
  PrefetchTuner() = default;

  StreamPrefetch plan() const { return kPrefetchChoices[current_].plan; }
  const char* name() const { return kPrefetchChoices[current_].name; }
  bool tuning() const { return tuning_; }
  // The step about to run is a trial: time it and pass the kernel's seconds to timed().
  bool timesNextStep() const { return tuning_ && warmUp_ == 0; }
  // Called after every fluid step; `seconds` counts only when timesNextStep() was true.
  void stepped(double seconds);
  // Fastest time per candidate [s] of this lattice's trials (empty if it did not tune).
  const std::map<std::string, double>& trials() const { return trials_; }
  // How the plan was chosen: "set" (the parameter), "remembered", "tuned", "tuning", "untuned",
  // "compiled out" (ROCKSCOUR_PREFETCH=OFF, or a device build).
  const std::string& origin() const { return origin_; }
  const std::string& key() const { return key_; }

  // The file that remembers the choices: $ROCKSCOUR_TUNING_FILE, else
  // $XDG_CACHE_HOME/rockscour/prefetch.txt, else ~/.cache/rockscour/prefetch.txt;
  // "" without a home (nothing is remembered).
  static std::string tuningFile();

 private:
  static constexpr int kRounds = 3;  // each candidate runs once per round; the fastest of its rounds counts
  static constexpr int kWarmUp = 2;  // steps before the first trial (first touch of the pages)
  int current_ = kPrefetchUntuned;
  bool tuning_ = false;
  int warmUp_ = 0, trial_ = 0;
  std::vector<double> best_;
  std::map<std::string, double> trials_;
  std::string origin_ = "untuned", key_;
};

}  // namespace rockscour::lbm
