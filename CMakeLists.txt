cmake_minimum_required(VERSION 3.16)
project(rockscour LANGUAGES C CXX)

# rockscour: YADE plugin with a Kokkos lattice-Boltzmann core.
#
# Targets:
#   rockscour_common, rockscour_lbm, rockscour_dem, rockscour_coupling
#                   static PIC libraries, one per layer of pkg/ (below)
#   _core           pybind11 module from plugin/binding/*.cpp, written to
#                   plugin/rockscour/ so `import rockscour._core` works
#   rockscour_device_check  the GPU check's runner (bench/device_check/driver.cpp)
# Options:
#   ROCKSCOUR_SINGLE_PRECISION (OFF)   -> ROCKSCOUR_SINGLE_PRECISION=1
#   ROCKSCOUR_NATIVE (ON)              -> -march=native
#   ROCKSCOUR_PACK_BYTES (auto)        -> cell pack of the CPU fluid kernel (auto: per ISA)
#   ROCKSCOUR_PREFETCH (ON)            -> software prefetch compiled in (plan chosen at run time)
#   ROCKSCOUR_FORCE_BUNDLED_KOKKOS (OFF)
#   ROCKSCOUR_CUDA (OFF)               -> refuse a Kokkos without CUDA (scripts/build_cuda.sh)
#   ROCKSCOUR_BUILD_TESTS (ON)         -> ctest test `pytest`
#   ROCKSCOUR_PYTHON (/usr/bin/python3)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
# compile_commands.json: tests/test_layers.py compiles probes with the layers' real flags.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(RockscourOptions)
include(RockscourPython)
include(RockscourKokkos)
if(ROCKSCOUR_CUDA AND NOT "CUDA" IN_LIST ROCKSCOUR_KOKKOS_BACKENDS)
  message(FATAL_ERROR "rockscour: ROCKSCOUR_CUDA=ON but Kokkos ${ROCKSCOUR_KOKKOS_ORIGIN} has the backends "
    "${ROCKSCOUR_KOKKOS_BACKENDS}, no CUDA: build the CUDA configuration with scripts/build_cuda.sh (it builds "
    "the pinned Kokkos with CUDA and passes -DKokkos_ROOT and Kokkos' nvcc_wrapper)")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(VTK COMPONENTS CommonCore CommonDataModel IOXML REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
# GLPK: the reference solver of the block-overlap linear programme (Debian
# libglpk-dev ships no CMake config, so header and library are looked up).
find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
find_library(GLPK_LIBRARY glpk REQUIRED)
# Qhull (reentrant C library): convex hulls of block vertices.
find_package(Qhull REQUIRED CONFIG)

message(STATUS "rockscour: Eigen ${Eigen3_VERSION}, VTK ${VTK_VERSION}, OpenMP ${OpenMP_CXX_VERSION}, GLPK ${GLPK_LIBRARY}")

# ---------------------------------------------------------------------------
# The core: one static PIC library per layer of pkg/, each seeing only the
# layers it may (waLBerla style). A module's include root holds links to the
# pkg/ folders it may include and nothing else, so `#include "pkg/dem/..."`
# in pkg/lbm fails to compile. Layers:
#   rockscour_common    pkg/common                 Kokkos, VTK
#   rockscour_lbm       pkg/lbm  (+ common)        Kokkos
#   rockscour_dem       pkg/dem  (+ common)        Eigen, GLPK, Qhull, Kokkos
#   rockscour_coupling  pkg/coupling (+ lbm, dem)  Eigen
# ---------------------------------------------------------------------------
set(ROCKSCOUR_INCLUDE_ROOTS "${CMAKE_CURRENT_BINARY_DIR}/layers")

# rockscour_layer(<name> SOURCES <files> [USES <layers it may include>] [LINKS <libraries>])
function(rockscour_layer name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "SOURCES;USES;LINKS")
  set(root "${ROCKSCOUR_INCLUDE_ROOTS}/${name}")
  file(REMOVE_RECURSE "${root}")
  file(MAKE_DIRECTORY "${root}/pkg")
  file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/pkg/${name}" "${root}/pkg/${name}" SYMBOLIC)
  add_library(rockscour_${name} STATIC ${ARG_SOURCES})
  set_target_properties(rockscour_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_features(rockscour_${name} PUBLIC cxx_std_17)
  # PUBLIC: a layer that uses this one sees it too (and what it uses).
  target_include_directories(rockscour_${name} PUBLIC "${root}")
  foreach(used IN LISTS ARG_USES)
    target_link_libraries(rockscour_${name} PUBLIC rockscour_${used})
  endforeach()
  target_link_libraries(rockscour_${name} PUBLIC ${ARG_LINKS})
endfunction()

file(GLOB ROCKSCOUR_COMMON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pkg/common/*.cpp")
file(GLOB ROCKSCOUR_LBM_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pkg/lbm/*.cpp")
file(GLOB ROCKSCOUR_DEM_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pkg/dem/*.cpp")
file(GLOB ROCKSCOUR_COUPLING_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pkg/coupling/*.cpp")

# The fused fluid kernel's specialisations, one unit per collision model and
# forcing choice (pkg/lbm/FluidStepLaunch.hpp), so `-j` compiles them side by side.
foreach(_rs_collision IN ITEMS MrtSuga BgkCollision)
  foreach(_rs_forcing IN ITEMS false true)
    set(ROCKSCOUR_STEP_COLLISION ${_rs_collision})
    set(ROCKSCOUR_STEP_FORCING ${_rs_forcing})
    set(_rs_unit "${CMAKE_CURRENT_BINARY_DIR}/generated/FluidStep_${_rs_collision}_${_rs_forcing}.cpp")
    configure_file("${CMAKE_CURRENT_SOURCE_DIR}/pkg/lbm/FluidStepInstance.cpp.in" "${_rs_unit}" @ONLY)
    list(APPEND ROCKSCOUR_LBM_SOURCES "${_rs_unit}")
  endforeach()
endforeach()

rockscour_layer(common SOURCES ${ROCKSCOUR_COMMON_SOURCES} LINKS Kokkos::kokkos OpenMP::OpenMP_CXX ${VTK_LIBRARIES})
rockscour_layer(lbm SOURCES ${ROCKSCOUR_LBM_SOURCES} USES common LINKS Kokkos::kokkos)
rockscour_layer(dem SOURCES ${ROCKSCOUR_DEM_SOURCES} USES common
  LINKS Kokkos::kokkos OpenMP::OpenMP_CXX Eigen3::Eigen ${GLPK_LIBRARY} Qhull::qhull_r)
target_include_directories(rockscour_dem SYSTEM PRIVATE "${GLPK_INCLUDE_DIR}")
rockscour_layer(coupling SOURCES ${ROCKSCOUR_COUPLING_SOURCES} USES lbm dem LINKS Eigen3::Eigen)
# The coverage integral's chord loops are clamps (min and max of doubles).
# GCC vectorises them only where it may assume that no floating-point
# operation traps (measured: a scalar loop with branches otherwise, most of
# the coverage's time). The project never unmasks floating-point exceptions.
# The vector loop sums each cell's chord lengths in another order (allowed by
# its omp simd reduction): fractions change by rounding, at most 3.3e-16.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/pkg/coupling/SolidCoverage.cpp"
                              PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
endif()
if(NOT ROCKSCOUR_PACK_BYTES STREQUAL "auto")
  if(NOT ROCKSCOUR_PACK_BYTES MATCHES "^(16|32|64|128)$")
    message(FATAL_ERROR "ROCKSCOUR_PACK_BYTES must be auto, 16, 32, 64 or 128 (got '${ROCKSCOUR_PACK_BYTES}')")
  endif()
  target_compile_definitions(rockscour_common PUBLIC ROCKSCOUR_PACK_BYTES=${ROCKSCOUR_PACK_BYTES})
endif()
if(DEFINED ROCKSCOUR_PREFETCH_BYTES)
  # The option it replaced: 0 meant no prefetch. A build folder configured with it keeps its meaning.
  message(WARNING "rockscour: ROCKSCOUR_PREFETCH_BYTES is gone (the distance is chosen at run time, the "
                  "'prefetch' parameter); use -DROCKSCOUR_PREFETCH=ON|OFF (0 is taken as OFF, other values as ON).")
  if(ROCKSCOUR_PREFETCH_BYTES EQUAL 0)
    set(ROCKSCOUR_PREFETCH OFF CACHE BOOL "" FORCE)
  else()
    set(ROCKSCOUR_PREFETCH ON CACHE BOOL "" FORCE)
  endif()
  unset(ROCKSCOUR_PREFETCH_BYTES CACHE)
endif()
if(ROCKSCOUR_PREFETCH)
  target_compile_definitions(rockscour_common PUBLIC ROCKSCOUR_PREFETCH=1)
else()
  target_compile_definitions(rockscour_common PUBLIC ROCKSCOUR_PREFETCH=0)
endif()
if(ROCKSCOUR_SINGLE_PRECISION)
  # Real (pkg/common/Real.hpp) is float in every layer that uses common.
  target_compile_definitions(rockscour_common PUBLIC ROCKSCOUR_SINGLE_PRECISION=1)
endif()
set(ROCKSCOUR_CORE_SOURCES ${ROCKSCOUR_COMMON_SOURCES} ${ROCKSCOUR_LBM_SOURCES} ${ROCKSCOUR_DEM_SOURCES}
  ${ROCKSCOUR_COUPLING_SOURCES})

# ---------------------------------------------------------------------------
# _core (pybind11 module) -> plugin/rockscour/_core.<abi>.so
# ---------------------------------------------------------------------------
file(GLOB ROCKSCOUR_BINDING_SOURCES CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/plugin/binding/*.cpp")
set(ROCKSCOUR_MODULE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/plugin/rockscour" CACHE PATH
  "Where the _core module is written (default: the package in plugin/)")

if(ROCKSCOUR_BINDING_SOURCES)
  pybind11_add_module(_core ${ROCKSCOUR_BINDING_SOURCES})
  # The bindings see every layer, and plugin/binding through the repository root.
  target_link_libraries(_core PRIVATE rockscour_coupling)
  target_include_directories(_core PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  # Boost.Python (Debian libboost-python1.74-dev): YADE's State vectors are
  # Boost.Python objects; BlockEngine reads the Eigen values they hold directly
  # instead of through Python (bench/yade_mode.py: YADE mode on 2 threads at
  # 1000 blocks went from 1.62-1.89x to 1.40-1.47x the standalone time).
  find_library(BOOST_PYTHON_LIBRARY
    NAMES boost_python${Python_VERSION_MAJOR}${Python_VERSION_MINOR} boost_python311 boost_python3 REQUIRED)
  target_link_libraries(_core PRIVATE ${BOOST_PYTHON_LIBRARY})
  # Benchmark drivers (timed loops) in a module of their own, not in the shipped _core.
  pybind11_add_module(_bench "${CMAKE_CURRENT_SOURCE_DIR}/plugin/bench_binding/bench_module.cpp")
  target_link_libraries(_bench PRIVATE rockscour_dem)
  target_include_directories(_bench PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  set_target_properties(_core _bench PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${ROCKSCOUR_MODULE_DIR}")
  foreach(_cfg IN ITEMS Debug Release RelWithDebInfo MinSizeRel)
    string(TOUPPER ${_cfg} _CFG)
    set_target_properties(_core _bench PROPERTIES
      LIBRARY_OUTPUT_DIRECTORY_${_CFG} "${ROCKSCOUR_MODULE_DIR}")
  endforeach()
  set(_rs_vtk_targets _core)
else()
  message(STATUS "rockscour: no plugin/binding/*.cpp yet; skipping the _core module")
  set(_rs_vtk_targets "")
endif()

list(APPEND _rs_vtk_targets rockscour_common)
if(_rs_vtk_targets AND COMMAND vtk_module_autoinit)
  vtk_module_autoinit(TARGETS ${_rs_vtk_targets} MODULES ${VTK_LIBRARIES})
endif()

# ---------------------------------------------------------------------------
# rockscour_device_check: the GPU check's runner (bench/device_check/driver.cpp),
# a plain executable for machines without the module's Python and libraries;
# --as-needed keeps it to the shared libraries it calls (no VTK, no Python).
# ---------------------------------------------------------------------------
add_executable(rockscour_device_check "${CMAKE_CURRENT_SOURCE_DIR}/bench/device_check/driver.cpp")
target_link_libraries(rockscour_device_check PRIVATE rockscour_coupling)
target_include_directories(rockscour_device_check PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_options(rockscour_device_check PRIVATE "-Wl,--as-needed")

# ---------------------------------------------------------------------------
# tests
# ---------------------------------------------------------------------------
enable_testing()
if(ROCKSCOUR_BUILD_TESTS)
  add_test(NAME pytest
    COMMAND "${PYTHON_EXECUTABLE}" -m pytest "${CMAKE_CURRENT_SOURCE_DIR}/tests" -q
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties(pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}/plugin"
    SKIP_RETURN_CODE 77)
endif()

# ---------------------------------------------------------------------------
# summary
# ---------------------------------------------------------------------------
list(LENGTH ROCKSCOUR_CORE_SOURCES _rs_ncore)
list(LENGTH ROCKSCOUR_BINDING_SOURCES _rs_nbind)
message(STATUS "rockscour: ---------------- configuration ----------------")
message(STATUS "rockscour:   build type        ${CMAKE_BUILD_TYPE}")
message(STATUS "rockscour:   Kokkos            ${ROCKSCOUR_KOKKOS_VERSION} ${ROCKSCOUR_KOKKOS_ORIGIN}")
message(STATUS "rockscour:   Kokkos backends   ${ROCKSCOUR_KOKKOS_BACKENDS}")
message(STATUS "rockscour:   single precision  ${ROCKSCOUR_SINGLE_PRECISION}")
message(STATUS "rockscour:   arch flags        ${ROCKSCOUR_ARCH_FLAGS}")
message(STATUS "rockscour:   pack bytes        ${ROCKSCOUR_PACK_BYTES}")
message(STATUS "rockscour:   prefetch          ${ROCKSCOUR_PREFETCH}")
message(STATUS "rockscour:   python            ${PYTHON_EXECUTABLE}")
message(STATUS "rockscour:   core sources      ${_rs_ncore}, binding sources ${_rs_nbind}")
message(STATUS "rockscour:   module output     ${ROCKSCOUR_MODULE_DIR}")
message(STATUS "rockscour: -----------------------------------------------")
