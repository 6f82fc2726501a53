cmake_minimum_required(VERSION 3.25)
project(cotilt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The instruction set the binaries are built for (docs/learner.md, "Instruction
# sets", gives what each costs):
#   auto      (default) x86-64-v3 (AVX2, FMA) when the processor building has it,
#             else portable. Every x86-64-v3 processor then computes the same
#             floating-point results, so they follow the ISA level, not the machine.
#   portable  any x86-64 processor (SSE2): the Debian package, a shared cluster build.
#   x86-64-v3 AVX2 and FMA (processors since about 2013-2015), without checking this one.
#   native    everything this processor has (-march=native); results may differ
#             on another machine.
# COTILT_NATIVE=ON (older build directories) means native.
set(COTILT_ISA "auto" CACHE STRING "Instruction set: auto, portable, x86-64-v3 or native")
set_property(CACHE COTILT_ISA PROPERTY STRINGS auto portable x86-64-v3 native)
option(COTILT_NATIVE "Same as COTILT_ISA=native (kept for older build directories)" OFF)
option(COTILT_WERROR "Treat compiler warnings as errors (test.sh and CI turn it on)" OFF)
option(COTILT_BUILD_GUI "Build the Qt Widgets GUI (ui/ and cotilt)" ON)

add_compile_options(-Wall -Wextra)
if(COTILT_WERROR)
  add_compile_options(-Werror)
endif()
include(${CMAKE_SOURCE_DIR}/cmake/CotiltIsa.cmake)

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
