# One CMakeLists for both builds of the core: native (g++, GoogleTest, ctest) and WebAssembly
# (emcmake; output to web/src/core/wasm for the TypeScript wrapper).
cmake_minimum_required(VERSION 3.20)
project(garment_fit CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/wasm-core/src/*.cpp)
add_library(gfcore STATIC ${CORE_SOURCES})
target_include_directories(gfcore PUBLIC ${CMAKE_SOURCE_DIR}/wasm-core/src)
target_link_libraries(gfcore PUBLIC Eigen3::Eigen)
target_compile_definitions(gfcore PUBLIC EIGEN_MPL2_ONLY)

if(EMSCRIPTEN)
  # Exceptions are caught at the boundary and returned as status codes (docs/toolchain.md).
  target_compile_options(gfcore PUBLIC -fexceptions)
  target_link_options(gfcore PUBLIC -fexceptions)
  add_executable(garment_fit_core ${CMAKE_SOURCE_DIR}/wasm-core/src/boundary.cpp)
  target_link_libraries(garment_fit_core PRIVATE gfcore)
  set_target_properties(garment_fit_core PROPERTIES
    SUFFIX ".mjs"
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_SOURCE_DIR}/web/src/core/wasm)
  target_link_options(garment_fit_core PRIVATE
    -O3
    -sMODULARIZE=1 -sEXPORT_ES6=1 -sEXPORT_NAME=createGarmentFitCore
    -sENVIRONMENT=web,worker
    -sALLOW_MEMORY_GROWTH=1 -sMAXIMUM_MEMORY=4GB
    -sDYNAMIC_EXECUTION=0 -sFILESYSTEM=0
    -sEXPORTED_FUNCTIONS=_malloc,_free
    -sEXPORTED_RUNTIME_METHODS=UTF8ToString,stringToUTF8,lengthBytesUTF8)
else()
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/native/*.cpp)
  add_executable(native_tests ${TEST_SOURCES})
  target_link_libraries(native_tests PRIVATE gfcore GTest::gtest_main)
  include(GoogleTest)
  gtest_discover_tests(native_tests)
  # Native benchmark of the stages (npm run bench calls it).
  if(EXISTS ${CMAKE_SOURCE_DIR}/tests/bench/bench_native.cpp)
    add_executable(bench_native ${CMAKE_SOURCE_DIR}/tests/bench/bench_native.cpp)
    target_link_libraries(bench_native PRIVATE gfcore)
  endif()
endif()
