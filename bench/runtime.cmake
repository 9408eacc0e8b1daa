# End-to-end benchmarks: each example run by the coupled executor, with and without cable force
# feedback (bench/runtime/bench_examples.cpp). Needs `include(${CMAKE_CURRENT_SOURCE_DIR}/runtime.cmake OPTIONAL)`
# in bench/CMakeLists.txt.
file(GLOB BENCH_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/runtime/*.cpp)
if(BENCH_RUNTIME_SOURCES)
  add_executable(bench_runtime ${BENCH_RUNTIME_SOURCES})
  target_link_libraries(bench_runtime PRIVATE marionette_runtime benchmark::benchmark)
  target_compile_definitions(bench_runtime PRIVATE MARIONETTE_EXAMPLES_DIR="${MARIONETTE_SOURCE_ROOT}/examples")
endif()
