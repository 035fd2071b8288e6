cmake_minimum_required(VERSION 3.25)
project(granlift VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRANLIFT_NATIVE "Compile with -march=native (binaries not portable)" OFF)
option(GRANLIFT_BUILD_TESTS "Build the test suite" ON)
option(GRANLIFT_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
option(GRANLIFT_MPI "Build the MPI layer (src/granlift/parallel) and its tests where OpenMPI is installed" ON)

find_package(OpenMP REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
# The contact law's eight-lane number type in the AVX-512 build (contact/lanes.hpp).
find_package(xsimd REQUIRED)
# Debian's xsimd 8.1 target names xtl among its link libraries, which xsimd needs only for its
# optional xtl complex numbers: where no xtl target exists, an empty one stands in (else the
# link would ask for a -lxtl that no package provides).
if(NOT TARGET xtl)
  add_library(xtl INTERFACE IMPORTED GLOBAL)
endif()

file(GLOB_RECURSE GRANLIFT_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/granlift/*.cpp)
# The MPI layer is a library of its own (below): the engine and `granlift` build without MPI.
list(FILTER GRANLIFT_SOURCES EXCLUDE REGEX "/src/granlift/parallel/")
# The pair pass also gets an AVX-512 build, chosen at run time (the binary stays portable).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-march=x86-64-v4 -mprefer-vector-width=512" GRANLIFT_HAS_AVX512_FLAGS)
if(GRANLIFT_HAS_AVX512_FLAGS AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/granlift/forces/pair_forces_avx512.cpp
    PROPERTIES COMPILE_OPTIONS "-march=x86-64-v4;-mprefer-vector-width=512")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/granlift/forces/pair_forces.cpp
    PROPERTIES COMPILE_DEFINITIONS GRANLIFT_AVX512_KERNEL)
else()
  list(REMOVE_ITEM GRANLIFT_SOURCES ${PROJECT_SOURCE_DIR}/src/granlift/forces/pair_forces_avx512.cpp)
endif()
add_library(granlift_engine STATIC ${GRANLIFT_SOURCES})
# The benchmark bed's cache lives in the build folder (perf/bench_bed.hpp).
set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/granlift/perf/bench_bed.cpp APPEND PROPERTY
             COMPILE_DEFINITIONS GRANLIFT_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_include_directories(granlift_engine PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_include_directories(granlift_engine SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(granlift_engine PUBLIC OpenMP::OpenMP_CXX fmt::fmt nlohmann_json::nlohmann_json
                                             tomlplusplus::tomlplusplus xsimd ${HDF5_C_LIBRARIES})
# spdlog stays inside the engine (study/log.cpp): its headers and definitions reach no other file.
target_link_libraries(granlift_engine PRIVATE spdlog::spdlog)
target_compile_options(granlift_engine PRIVATE -Wall -Wextra)
# Same floating-point results on every code path (baseline and AVX-512 clones, any thread
# count): no contraction into FMA; sqrt without errno so the force loop vectorises.
target_compile_options(granlift_engine PUBLIC -ffp-contract=off -fno-math-errno)
if(GRANLIFT_NATIVE)
  target_compile_options(granlift_engine PUBLIC -march=native)
endif()

# The ranks of an MPI run (docs/mpi.md): built where Debian's libopenmpi-dev is installed.
if(GRANLIFT_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
endif()
if(MPI_CXX_FOUND)
  file(GLOB GRANLIFT_PARALLEL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/granlift/parallel/*.cpp)
  add_library(granlift_parallel STATIC ${GRANLIFT_PARALLEL_SOURCES})
  target_link_libraries(granlift_parallel PUBLIC granlift_engine MPI::MPI_CXX)
  target_compile_options(granlift_parallel PRIVATE -Wall -Wextra)
  message(STATUS "granlift: MPI layer (MPI ${MPI_CXX_VERSION}, ${MPIEXEC_EXECUTABLE})")
else()
  message(STATUS "granlift: no MPI (install libopenmpi-dev for the MPI layer and its tests)")
endif()

add_executable(granlift apps/granlift/main.cpp)
target_link_libraries(granlift PRIVATE granlift_engine CLI11::CLI11)
target_compile_definitions(granlift PRIVATE
  GRANLIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# With the MPI layer, `mpirun -np N granlift bench` runs on N ranks; started on its own, granlift
# never initialises MPI.
if(TARGET granlift_parallel)
  target_link_libraries(granlift PRIVATE granlift_parallel)
  target_compile_definitions(granlift PRIVATE GRANLIFT_WITH_MPI=1)
endif()

if(GRANLIFT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRANLIFT_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
