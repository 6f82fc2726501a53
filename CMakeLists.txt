cmake_minimum_required(VERSION 3.25)
project(cotilt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# cotilt is built on the machine it runs on (run.sh / test.sh), so by default the
# learner's matrix products use every vector unit the processor has.
option(COTILT_NATIVE "Compile for this machine's processor (-march=native)" ON)
option(COTILT_BUILD_GUI "Build the Qt Widgets GUI (ui/ and cotilt)" ON)

add_compile_options(-Wall -Wextra)
if(COTILT_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(box2d 2.4 REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(Qt6 REQUIRED COMPONENTS Core Network Sql Concurrent Test)
if(COTILT_BUILD_GUI)
  find_package(Qt6 REQUIRED COMPONENTS Gui Widgets Charts OpenGL OpenGLWidgets)
endif()
qt_standard_project_setup()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
# The git revision header base/ writes at every build; the version tests and the
# package's version read it too.
set(COTILT_REVISION_HEADER ${CMAKE_BINARY_DIR}/base/generated/cotilt_git_revision.h)
include(CotiltTesting)
include(CotiltInstall)
enable_testing()

# Dependencies point one way: ui -> report -> app -> {base, agent, sim, robot}; robot -> sim
# (twin). base/ (QtCore) is what every program shares: resources, version, axis ticks.
set(COTILT_MODULES base agent sim robot app)
if(COTILT_BUILD_GUI)
  list(APPEND COTILT_MODULES report ui)
endif()
foreach(module IN LISTS COTILT_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(tests)
# Installing and the Debian package: resources, desktop file, icon, AppStream
# metadata, changelog, CPack (docs/install.md).
add_subdirectory(packaging)
