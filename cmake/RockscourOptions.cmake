# Build type, user options and global compiler flags for rockscour.

option(ROCKSCOUR_SINGLE_PRECISION "Use float instead of double in the LBM core" OFF)
option(ROCKSCOUR_NATIVE "Compile with -march=native" ON)
option(ROCKSCOUR_FORCE_BUNDLED_KOKKOS
  "Skip find_package(Kokkos) and always build the pinned Kokkos 3.4.01" OFF)
option(ROCKSCOUR_BUILD_TESTS "Register the pytest suite with ctest" ON)
option(ROCKSCOUR_CUDA "Require a Kokkos with CUDA (scripts/build_cuda.sh builds one and this configuration)" OFF)
set(ROCKSCOUR_PACK_BYTES "auto" CACHE STRING
  "Bytes per cell pack of the CPU fluid kernels: auto (each collision model's choice for the target instruction set) or 16, 32, 64, 128 for all")
option(ROCKSCOUR_PREFETCH
  "Software prefetch in the CPU fluid kernels (the plan is chosen at run time: pkg/lbm/PrefetchTuning.hpp); OFF compiles it out" ON)

get_property(_rockscour_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
if(NOT _rockscour_multi_config AND NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING
    "Build type (Debug Release RelWithDebInfo MinSizeRel)" FORCE)
  set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS
    Debug Release RelWithDebInfo MinSizeRel)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Everything (including the bundled Kokkos) ends up in a Python extension.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# CMake's Release default is already "-O3 -DNDEBUG" for GCC/Clang; make sure.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  if(NOT CMAKE_CXX_FLAGS_RELEASE MATCHES "-O3")
    string(APPEND CMAKE_CXX_FLAGS_RELEASE " -O3")
  endif()
endif()

# -march=native: applied directory-wide (before Kokkos is added) so that the
# bundled Kokkos and our code are compiled for the same ISA.
set(ROCKSCOUR_ARCH_FLAGS "")
if(ROCKSCOUR_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-march=native" ROCKSCOUR_HAVE_MARCH_NATIVE)
  if(ROCKSCOUR_HAVE_MARCH_NATIVE)
    set(ROCKSCOUR_ARCH_FLAGS "-march=native")
    add_compile_options(-march=native)
    # On AVX-512 the LBM kernel's cell packs are 64 bytes: let GCC use whole AVX-512
    # registers where the CPU has them (measured faster than 256-bit halves).
    check_cxx_compiler_flag("-mprefer-vector-width=512" ROCKSCOUR_HAVE_PREFER_512)
    if(ROCKSCOUR_HAVE_PREFER_512)
      add_compile_options(-mprefer-vector-width=512)
      string(APPEND ROCKSCOUR_ARCH_FLAGS " -mprefer-vector-width=512")
    endif()
  else()
    message(WARNING "rockscour: ROCKSCOUR_NATIVE=ON but the compiler rejects -march=native; ignoring")
  endif()
endif()
