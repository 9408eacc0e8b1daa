# The script test runner (`marionette test`): runs scripts with the RecordingExecutor test double.
add_executable(test_runner test_runner.cpp test_golden.cpp ${MARIONETTE_SOURCE_ROOT}/tests/runtime/recording_executor.cpp)
target_link_libraries(test_runner PRIVATE marionette_runtime GTest::gtest_main GTest::gmock)
gtest_discover_tests(test_runner DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit;test_runner")
