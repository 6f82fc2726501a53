# Tests of ui/. Widget suites run offscreen; GL suites (GL) under the X server
# test.sh provides (xvfb-run). The OSMesa suite needs no X at all.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# OSMesa first: otherwise glvnd's libOpenGL (pulled in by Qt's GUI libraries)
# takes the gl* symbols and the image stays blank (HEADLESS.md).
cotilt_add_test(NAME test_ui_tray_renderer_osmesa
  SOURCES test_tray_renderer_osmesa.cpp
  LIBS PkgConfig::OSMESA cotilt_ui)

# The experimenter's click-through: widgets offscreen, then the same with the
# live GL tray view under X.
cotilt_add_test(NAME test_ui_click_through
  SOURCES test_click_through.cpp gui_test_support.h
  LIBS cotilt_ui TIMEOUT 120)
cotilt_add_test(NAME test_ui_click_through_gl GL
  SOURCES test_click_through.cpp gui_test_support.h
  LIBS cotilt_ui TIMEOUT 120)
target_compile_definitions(test_ui_click_through_gl PRIVATE COTILT_UI_TEST_GL)
