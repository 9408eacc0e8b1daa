cmake_minimum_required(VERSION 3.25)
project(marionette VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MARIONETTE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MARIONETTE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(MARIONETTE_BENCH "Build the benchmarks" ON)
option(MARIONETTE_WERROR "Treat warnings as errors" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(MARIONETTE_WERROR)
  add_compile_options(-Werror)
endif()
if(MARIONETTE_SANITIZE)
  # Hidden visibility: at -O1 our objects keep out-of-line copies of Eigen's inline allocation
  # functions, and the test executables would export them to Debian's libompl, whose Eigen is
  # configured otherwise (ASan: "free on address which was not malloc()-ed" inside
  # ompl::base::ProjectionMatrix::ComputeRandom). Hidden, they bind inside our code only.
  add_compile_options(-fvisibility=hidden)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MARIONETTE_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(NOT MARIONETTE_FUZZ)
  find_package(NLopt REQUIRED)
  find_package(fcl REQUIRED)
  # OMPL 1.5 (libompl-dev): the approach planner's RRT and path simplification (solver/planning).
  find_package(ompl REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(GTest REQUIRED)
  if(MARIONETTE_BENCH)
    find_package(benchmark REQUIRED)
  endif()
endif()

# Every module includes headers by their path from the repository root: #include "lang/lexer.hpp".
set(MARIONETTE_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
add_compile_definitions(MARIONETTE_VERSION="${PROJECT_VERSION}")

add_subdirectory(lang)
if(MARIONETTE_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(solver)
add_subdirectory(runtime)

enable_testing()
add_subdirectory(tests)
if(MARIONETTE_BENCH)
  add_subdirectory(bench)
endif()
