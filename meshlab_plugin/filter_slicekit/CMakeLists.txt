# SliceKit filter plugin for MeshLab, in the layout of MeshLab's own filter
# plugins, built out of tree against a MeshLab source tree (headers only).
#   -DMESHLAB_SRC_DIR=<tree>     a MeshLab source tree (fetch_sources.sh gets one)
#   -DSLICEKIT_MESHLAB_API=2025.07|2020.09
#   -DMESHLAB_COMMON_LIB=<path>  libmeshlab-common.so of the MeshLab that loads the plugin
#   -DSLICEKIT_LIB=<path>        libslicekit.so (cargo build --release -p slicekit-ffi)
#   -DSLICEKIT_INCLUDE_DIR=<dir> ffi/include (slicekit.h, slicekit.hpp)
# Normally driven by ../build.sh.
cmake_minimum_required(VERSION 3.16)
project(filter_slicekit LANGUAGES CXX)

set(MESHLAB_SRC_DIR "" CACHE PATH "MeshLab source tree")
set(SLICEKIT_MESHLAB_API "2025.07" CACHE STRING "MeshLab plugin API: 2025.07 or 2020.09")
set(MESHLAB_COMMON_LIB "" CACHE FILEPATH "libmeshlab-common.so to link")
set(SLICEKIT_LIB "" CACHE FILEPATH "libslicekit.so")
set(SLICEKIT_INCLUDE_DIR "" CACHE PATH "SliceKit C/C++ headers")
foreach(v MESHLAB_SRC_DIR MESHLAB_COMMON_LIB SLICEKIT_LIB SLICEKIT_INCLUDE_DIR)
  if(NOT EXISTS "${${v}}")
    message(FATAL_ERROR "${v} is not set or does not exist ('${${v}}')")
  endif()
endforeach()

set(CMAKE_AUTOMOC ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
find_package(Eigen3 REQUIRED)

if(SLICEKIT_MESHLAB_API STREQUAL "2020.09")
  set(CMAKE_CXX_STANDARD 14)
  find_package(Qt5 REQUIRED COMPONENTS Core Gui Widgets OpenGL Xml)
  set(adapter filter_slicekit_2020.cpp)
  set(vcg_dir "${MESHLAB_SRC_DIR}/vcglib")
  set(defs MESHLAB_SCALAR=float SLICEKIT_MESHLAB_2020)
  set(qt Qt5::Core Qt5::Gui Qt5::Widgets Qt5::OpenGL Qt5::Xml)
elseif(SLICEKIT_MESHLAB_API STREQUAL "2025.07")
  set(CMAKE_CXX_STANDARD 17)
  find_package(Qt5 REQUIRED COMPONENTS Core Gui Widgets OpenGL Xml Network)
  set(adapter filter_slicekit_2025.cpp)
  set(vcg_dir "${MESHLAB_SRC_DIR}/src/vcglib")
  # pymeshlab's MeshLab is "2025.07d": its loader compares the version and the precision.
  set(defs MESHLAB_VERSION=2025.07d MESHLAB_SCALAR=double)
  set(qt Qt5::Core Qt5::Gui Qt5::Widgets Qt5::OpenGL Qt5::Xml Qt5::Network)
else()
  message(FATAL_ERROR "SLICEKIT_MESHLAB_API must be 2025.07 or 2020.09")
endif()
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# The Rust cdylib has SONAME libslicekit.so; it is copied next to the plugin.
add_library(slicekit SHARED IMPORTED)
set_target_properties(slicekit PROPERTIES IMPORTED_LOCATION "${SLICEKIT_LIB}" IMPORTED_SONAME libslicekit.so)
add_library(meshlab_common SHARED IMPORTED)
set_target_properties(meshlab_common PROPERTIES IMPORTED_LOCATION "${MESHLAB_COMMON_LIB}"
                                                IMPORTED_SONAME libmeshlab-common.so)

add_library(filter_slicekit MODULE slicekit_core.cpp ${adapter})
target_compile_definitions(filter_slicekit PRIVATE ${defs})
target_include_directories(filter_slicekit PRIVATE "${SLICEKIT_INCLUDE_DIR}")
# MeshLab's and vcglib's headers as SYSTEM: they warn a lot under g++ 12.
target_include_directories(filter_slicekit SYSTEM PRIVATE "${MESHLAB_SRC_DIR}/src" "${vcg_dir}" "${EIGEN3_INCLUDE_DIR}")
target_compile_options(filter_slicekit PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(filter_slicekit PRIVATE slicekit meshlab_common ${qt})
# Find libslicekit.so beside the plugin; libmeshlab-common and Qt are already
# loaded by the host (pymeshlab or meshlab) and resolve by SONAME.
set_target_properties(filter_slicekit PROPERTIES PREFIX "lib" BUILD_WITH_INSTALL_RPATH TRUE INSTALL_RPATH "$ORIGIN")
