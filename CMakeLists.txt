# droptest: one build. The Makefile beside this file only wraps it for the README commands.
cmake_minimum_required(VERSION 3.18)
project(droptest VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
add_compile_options(-Wall -Wextra -pedantic)

option(DROPTEST_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
if(DROPTEST_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies: Debian 12 packages, found through their own CMake configs or pkg-config.
find_package(SUNDIALS 6.4 REQUIRED)          # libsundials-dev
find_package(cJSON CONFIG REQUIRED)          # libcjson-dev
find_package(PkgConfig REQUIRED)
pkg_check_modules(LUA REQUIRED IMPORTED_TARGET lua5.4)   # liblua5.4-dev

# core/: the physics and the run engine. Knows nothing of Lua or SQLite.
add_library(droptest_core STATIC
  core/table.c core/strut.c core/tire.c core/gear.c
  core/sunfast.c core/solver.c core/metrics.c core/drop.c)
target_include_directories(droptest_core PUBLIC core)
target_link_libraries(droptest_core PUBLIC
  SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared m)

# lua/: the host, the sandbox and the gear-file loader.
add_library(droptest_host STATIC lua/sandbox.c lua/gearfile.c lua/verb_simulate.c)
target_include_directories(droptest_host PUBLIC lua)
target_compile_definitions(droptest_host PUBLIC _POSIX_C_SOURCE=200809L
  DROPTEST_VERSION="${PROJECT_VERSION}")
target_link_libraries(droptest_host PUBLIC droptest_core PkgConfig::LUA ${CJSON_LIBRARIES})
target_include_directories(droptest_host PUBLIC ${CJSON_INCLUDE_DIRS})

add_executable(droptest lua/main.c)
target_link_libraries(droptest PRIVATE droptest_host)

enable_testing()
add_subdirectory(tests)
