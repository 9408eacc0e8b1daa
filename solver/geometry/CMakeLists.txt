# The environment as queryable geometry (closed-form signed distances of planes, boxes, spheres,
# cylinders, capsules and triangle surfaces): depends on Eigen and the error vocabulary
# (solver/common) only.
add_library(marionette_geometry STATIC shapes.cpp surface.cpp)
target_include_directories(marionette_geometry PUBLIC ${MARIONETTE_SOURCE_ROOT})
target_link_libraries(marionette_geometry PUBLIC marionette_common Eigen3::Eigen)
