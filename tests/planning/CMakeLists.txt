# The approach planner alone (label unit) and the scripts of issue 20 end to end (label
# planning_scripts: about 30 s in the Release build, left out of the sanitizer build's `-L unit`).
add_executable(test_planning ${CMAKE_CURRENT_SOURCE_DIR}/test_approach_planner.cpp)
target_link_libraries(test_planning PRIVATE marionette_planning GTest::gtest_main)
target_include_directories(test_planning PRIVATE ${MARIONETTE_SOURCE_ROOT}/tests)
gtest_discover_tests(test_planning DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit LABELS planning)

add_executable(test_approach_scripts ${CMAKE_CURRENT_SOURCE_DIR}/test_approach_scripts.cpp)
target_link_libraries(test_approach_scripts PRIVATE marionette_runtime GTest::gtest_main)
target_compile_definitions(test_approach_scripts PRIVATE MARIONETTE_TEST_SCRIPTS_DIR="${MARIONETTE_SOURCE_ROOT}/tests/scripts")
gtest_discover_tests(test_approach_scripts DISCOVERY_TIMEOUT 60 PROPERTIES LABELS planning_scripts)
