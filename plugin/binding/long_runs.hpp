#pragma once
// Long runs from Python: one step at a time, with Ctrl-C (SIGINT) noticed
// between steps, so an interrupted run stops after a whole step with its
// state consistent and raises KeyboardInterrupt; and one run per object at a
// time, refused with an error (not a crash) from a second Python thread.
#include <chrono>
#include <stdexcept>
#include <string>
#include <unordered_set>
#include <utility>

#include <pybind11/pybind11.h>

namespace rockscour::binding {

// Runs step(1) `steps` times. holdsGil: whether the caller holds the GIL
// (else it is taken only to look at the signals, at most every 50 ms).
template <class Step>
void runInterruptibly(long long steps, bool holdsGil, Step&& step) {
  using Clock = std::chrono::steady_clock;
  constexpr auto every = std::chrono::milliseconds(50);
  auto lastLook = Clock::now();
  for (long long done = 0; done < steps; ++done) {
    step();
    if (done + 1 == steps || Clock::now() - lastLook < every) continue;
    lastLook = Clock::now();
    if (holdsGil) {
      if (PyErr_CheckSignals() != 0) throw pybind11::error_already_set();
    } else {
      pybind11::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) throw pybind11::error_already_set();
    }
  }
}

// Marks `object` as running for its lifetime. Created and destroyed with the
// GIL held, which guards the set.
class RunGuard {
 public:
  RunGuard(const void* object, const std::string& what) : object_(object) {
    if (!running().insert(object).second)
      throw std::runtime_error(what + ": this object is already running in another Python thread; one object "
                               "takes one run at a time (use one object per thread)");
  }
  ~RunGuard() { running().erase(object_); }
  RunGuard(const RunGuard&) = delete;
  RunGuard& operator=(const RunGuard&) = delete;

  // Refuse to change an object while it runs in another thread.
  static void requireIdle(const void* object, const std::string& what) {
    if (running().count(object))
      throw std::runtime_error(what + ": refused while this object runs in another Python thread");
  }

 private:
  static std::unordered_set<const void*>& running() {
    static std::unordered_set<const void*> set;
    return set;
  }
  const void* object_;
};

// A member function as a Python method refused while its object runs in another thread.
template <class T, class R, class... Args>
auto whenIdle(const char* what, R (T::*method)(Args...)) {
  return [what, method](T& self, Args... args) -> R {
    RunGuard::requireIdle(&self, what);
    return (self.*method)(std::forward<Args>(args)...);
  };
}

}  // namespace rockscour::binding
