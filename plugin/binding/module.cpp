// Python module rockscour._core: initialises Kokkos once per process and
// exposes the compiled core. One file per package of pkg/ registers its part.
#include <cstdio>
#include <cstdlib>

#include <Kokkos_Core.hpp>
#if defined(KOKKOS_ENABLE_OPENMP)
#include <omp.h>
#endif
#include <pybind11/pybind11.h>

#include "pkg/common/MemoryBandwidth.hpp"
#include "pkg/common/Pack.hpp"
#include "pkg/common/Prefetch.hpp"
#include "pkg/lbm/BgkCollision.hpp"
#include "pkg/lbm/MrtSuga.hpp"
#include "pkg/lbm/PrefetchTuning.hpp"
#include "pkg/common/VtkImageSeries.hpp"
#include "pkg/common/Real.hpp"
#include "plugin/binding/bindings.hpp"

namespace py = pybind11;

namespace rockscour::binding {

// Objects holding Kokkos views must be gone before Kokkos::finalize; the
// count lets the exit hook skip finalize when Python still keeps some alive.
int& liveKokkosObjects() {
  static int count = 0;
  return count;
}

#if defined(KOKKOS_ENABLE_OPENMP) && KOKKOS_VERSION < 40000
// Kokkos 3's OpenMP backend keeps its instance in a thread-local pointer set
// only in the thread that initialised it; YADE runs engines in a thread of
// its own (O.run), where Kokkos would refuse to make Views and run kernels
// serially. Adopting the instance is safe while the two threads never use
// Kokkos at once: the bindings that YADE engines call hold the GIL.
static Kokkos::Impl::OpenMPExec* initialisingInstance = nullptr;
static void useKokkosInThisThread() {
  if (Kokkos::Impl::t_openmp_instance) return;
  Kokkos::Impl::t_openmp_instance = initialisingInstance;
  // This thread's OpenMP team has worker threads of its own (libgomp keeps a
  // pool per master thread) whose thread-local hardware ids Kokkos never set:
  // all 0, so a ScatterView's per-thread copies (the bodies' load sums) were
  // shared by the threads, a race (seen in YADE on 2 threads: the coupling
  // loads changed from run to run). Set them as Kokkos::initialize does.
#pragma omp parallel num_threads(Kokkos::Impl::g_openmp_hardware_max_threads)
  Kokkos::Impl::t_openmp_hardware_id = omp_get_thread_num();
}
#else
static void useKokkosInThisThread() {}
#endif

}  // namespace rockscour::binding

PYBIND11_MODULE(_core, m) {
  m.doc() = "rockscour compiled core (Kokkos lattice Boltzmann, DEM, coupling)";
  if (!Kokkos::is_initialized()) {
    // Kokkos only warns when OMP_PROC_BIND is unset; the thread placement is
    // left to the OpenMP runtime and the user (benchmarks set it explicitly).
    setenv("OMP_PROC_BIND", "false", 0);
    // Threads: OMP_NUM_THREADS as usual for OpenMP; ROCKSCOUR_THREADS overrides.
#if KOKKOS_VERSION >= 40000
    Kokkos::InitializationSettings args;
    if (const char* t = std::getenv("ROCKSCOUR_THREADS")) args.set_num_threads(std::atoi(t));
#else
    Kokkos::InitArguments args;
    if (const char* t = std::getenv("ROCKSCOUR_THREADS")) args.num_threads = std::atoi(t);
#endif
    Kokkos::initialize(args);
#if defined(KOKKOS_ENABLE_OPENMP) && KOKKOS_VERSION < 40000
    rockscour::binding::initialisingInstance = Kokkos::Impl::t_openmp_instance;
#endif
    auto atexit = py::module_::import("atexit");
    atexit.attr("register")(py::cpp_function([]() {
      // ParaView files still being written in the background are finished first.
      if (const int failed = rockscour::flushAllVtkSeries())
        std::fprintf(stderr, "rockscour: %d ParaView file(s) could not be written\n", failed);
      if (Kokkos::is_initialized() && rockscour::binding::liveKokkosObjects() == 0)
        Kokkos::finalize();
    }));
  }
  m.def("use_kokkos_in_this_thread", &rockscour::binding::useKokkosInThisThread,
        "Let the calling thread (e.g. the one YADE's O.run steps engines in) use the Kokkos instance of the "
        "thread that imported rockscour. Only one thread may use Kokkos at a time (the GIL serialises them).");
  m.def("kokkos_info", []() {
    py::dict d;
    d["execution_space"] = Kokkos::DefaultExecutionSpace::name();
    d["concurrency"] = Kokkos::DefaultExecutionSpace::concurrency();
    d["version"] = KOKKOS_VERSION;
    d["real_bytes"] = int(sizeof(rockscour::Real));
    py::dict pack;
    pack["bgk"] = rockscour::packBytes(rockscour::lbm::BgkCollision<rockscour::Real>::packBytes);
    pack["mrt"] = rockscour::packBytes(rockscour::lbm::MrtSuga<rockscour::Real>::packBytes);
    d["pack_bytes"] = pack;
    d["vector_bytes"] = rockscour::kVectorBytes;
    d["prefetch_compiled"] = rockscour::kPrefetchCompiled;
    d["prefetch_file"] = rockscour::lbm::PrefetchTuner::tuningFile();
    return d;
  }, "Kokkos execution space, thread count, version, floating-point size, the target's vector register, the "
     "CPU fluid kernels' cell packs (per collision model), whether software prefetch is compiled in, and the "
     "file that remembers the tuned prefetch plans.");
  m.def("copy_bandwidth", [](double bytes, int repeats) {
    const auto b = rockscour::measureCopyBandwidth(bytes, repeats);
    return b.bytesPerSecond;
  }, py::arg("array_bytes") = 512e6, py::arg("repeats") = 10,
  "STREAM-like copy bandwidth [bytes/s] (read + write) of the default execution space.");
  rockscour::binding::bindLbm(m);
  rockscour::binding::bindParameters(m);
  rockscour::binding::bindDem(m);
  rockscour::binding::bindCollider(m);
  rockscour::binding::bindContactLp(m);
  rockscour::binding::bindBlockSystem(m);
  rockscour::binding::bindRockMass(m);
  rockscour::binding::bindCoupling(m);
  rockscour::binding::bindYadeExchange(m);  // YadeBodies derives from bindCoupling's RigidBodyAccessor
}
