# libFuzzer targets for the input parsers: a project of its own, built with clang by
# scripts/fuzz into build-fuzz/ (the main build does not include it).
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
# The io sources are compiled again here with the sanitizers, and toml++ and fmt are used
# header-only so that their parsing and formatting code is instrumented too.
cmake_minimum_required(VERSION 3.25)
project(granlift_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang with libFuzzer (Debian: clang, "
                      "libclang-rt-14-dev): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
find_path(TOMLPP_INCLUDE toml++/toml.h REQUIRED)
find_path(FMT_INCLUDE fmt/format.h REQUIRED)

# Every sanitizer report aborts (no recovery), so libFuzzer counts it as a crash.
set(sanitizers address,undefined)
set(instrument -fsanitize=fuzzer-no-link,${sanitizers} -fno-sanitize-recover=all
               -fno-omit-frame-pointer)

add_library(granlift_io_fuzz STATIC
  ${root}/src/granlift/io/config.cpp
  ${root}/src/granlift/io/study_config.cpp
  ${root}/src/granlift/io/toml_util.cpp
  ${root}/src/granlift/io/config_table.cpp
  ${root}/src/granlift/io/particle_csv.cpp
  ${root}/src/granlift/io/atomic_file.cpp
  ${root}/src/granlift/neighbor/cell_list.cpp
  ${root}/src/granlift/core/particles.cpp)
target_include_directories(granlift_io_fuzz PUBLIC ${root}/src)
target_include_directories(granlift_io_fuzz SYSTEM PUBLIC ${TOMLPP_INCLUDE} ${FMT_INCLUDE})
target_compile_definitions(granlift_io_fuzz PUBLIC TOML_HEADER_ONLY=1 FMT_HEADER_ONLY=1)
target_compile_options(granlift_io_fuzz PUBLIC ${instrument} -O1 -g)

foreach(target config csv)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE granlift_io_fuzz)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,${sanitizers})
endforeach()
