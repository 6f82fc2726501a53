# sim/: the Box2D tray (layouts, dynamics, sensor model, path following). No Qt.
find_package(nlohmann_json 3 REQUIRED)

add_library(cotilt_sim STATIC
  src/layout.cpp
  src/layout_geometry.cpp
  src/layout_geometry.h
  src/layout_generator.cpp
  src/path.cpp
  src/tray_world.cpp
)
target_include_directories(cotilt_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cotilt_sim PUBLIC box2d::box2d PRIVATE nlohmann_json::nlohmann_json)
