# ui/: every widget of the GUI (cotilt). Talks to app/ only.
find_package(OpenGL REQUIRED COMPONENTS OpenGL)

add_library(cotilt_ui STATIC
  src/tray_geometry.h
  src/tray_geometry.cpp
  src/tray_renderer.h
  src/tray_renderer.cpp
)
target_include_directories(cotilt_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The renderer calls GL entry points directly (so it also draws into an OSMesa
# context in tests); OpenGL::OpenGL is glvnd's libOpenGL.
target_link_libraries(cotilt_ui PUBLIC cotilt_sim Qt6::Gui OpenGL::OpenGL)
