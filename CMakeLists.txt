cmake_minimum_required(VERSION 3.25)
project(poreflow VERSION 0.5.0 LANGUAGES CXX)

# Release by default: physics runs and benchmarks are meaningless in Debug.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Binaries must run on every node of a cluster, so no -march=native unless asked for.
option(POREFLOW_NATIVE "Compile for this machine's CPU (-march=native)" OFF)
option(POREFLOW_BUILD_TESTS "Build the test suite" ON)
option(POREFLOW_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(POREFLOW_TSAN "Build with ThreadSanitizer" OFF)
# The sanitizer builds (CMakePresets.json) run the unit tier only: the validation tier's physics
# runs would take hours under them and exercise no code the unit tier does not.
option(POREFLOW_UNIT_TIER_ONLY "Register only the unit tier's tests" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow)
# Implicit conversions that can lose a value (double to int, 64 to 32 bits), for g++; clang's
# -Wconversion also flags every signed/unsigned mix, which the fuzz build need not hear about.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wconversion)
endif()
if(POREFLOW_NATIVE)
  add_compile_options(-march=native)
endif()
if(POREFLOW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# The opt-in fuzz build (tests/fuzz/): every library instrumented for libFuzzer's coverage.
option(POREFLOW_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(POREFLOW_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(POREFLOW_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
# Debian's libcgal-dev (header-only CGAL 5): the Voronoi frame.
find_package(CGAL REQUIRED)

add_subdirectory(engine)
add_subdirectory(orchestrator)

if(POREFLOW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
