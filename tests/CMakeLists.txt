include(GoogleTest)
add_subdirectory(support)
add_subdirectory(lang)
add_subdirectory(cable)
add_subdirectory(manikin)
add_subdirectory(ergonomics)
add_subdirectory(diagnostics)
add_subdirectory(posture)
add_subdirectory(runtime)
add_subdirectory(coupling)
add_subdirectory(planning)
add_subdirectory(test_runner)
add_subdirectory(repl)
add_subdirectory(report)

# The include layering of the sources (scripts/check_layering.sh, docs/architecture.md "Folders as
# built"): lang/ stands alone, solver/ never reaches lang/ or runtime/, internal/ headers stay in
# their module. Needs git (the tracked files); a source tarball without .git skips it.
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${CMAKE_SOURCE_DIR}/.git)
  add_test(NAME Architecture.IncludesKeepTheLayering COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check_layering.sh
                                                             ${CMAKE_SOURCE_DIR})
  set_tests_properties(Architecture.IncludesKeepTheLayering PROPERTIES LABELS unit)
endif()
