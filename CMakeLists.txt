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

# make fuzz: every library instrumented for libFuzzer (clang only), the targets in tests/fuzz/.
option(DROPTEST_FUZZ "Build the fuzz targets (clang: libFuzzer, ASan, UBSan)" OFF)
if(DROPTEST_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DROPTEST_FUZZ needs clang (CC=clang), not ${CMAKE_C_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies: Debian 12 packages, found through their own CMake configs or pkg-config.
include(cmake/sundials.cmake)               # SUNDIALS: built from Debian's source, or libsundials-dev
find_package(cJSON CONFIG REQUIRED)          # libcjson-dev
find_package(PkgConfig REQUIRED)
pkg_check_modules(LUA REQUIRED IMPORTED_TARGET lua5.4)   # liblua5.4-dev
pkg_check_modules(SQLITE REQUIRED IMPORTED_TARGET sqlite3>=3.37)  # libsqlite3-dev (STRICT)
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle)  # nettle-dev: SHA-256, base64
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)  # libplplot-dev (+ plplot-driver-cairo)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)    # libnlopt-dev: calibration
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)  # libmodbus-dev: the modbus driver
find_package(Threads REQUIRED)               # the modbus driver's heartbeat

# core/: the physics and the run engine. Knows nothing of Lua or SQLite.
add_library(droptest_core STATIC
  core/table.c core/check.c core/fieldtab.c core/strut.c core/tire.c core/gear.c
  core/sunfast.c core/solver.c core/metrics.c core/condition.c core/drop.c core/model.c core/rig.c core/rigmodel.c core/calibrate.c core/orifice.c core/batch.c core/units.c core/names.c
  core/bench/bench.c core/bench/sim.c core/bench/replay.c core/bench/modbus.c core/bench/emulate.c)
target_include_directories(droptest_core PUBLIC core core/bench)
target_link_libraries(droptest_core PUBLIC ${DROPTEST_SUNDIALS_LIBS} PkgConfig::NLOPT
  PkgConfig::MODBUS Threads::Threads m)

# db/: the results store, its reports and plots, and the output files (outfile). The migrations
# are SQL files embedded into the program.
# Text the program carries inside: the database migrations and the Lua half of the campaign
# library, embedded at build time by cmake/embed.cmake.
function(droptest_embed out prefix)
  string(REPLACE ";" "|" files "${ARGN}")
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${out} -DPREFIX=${prefix} "-DFILES=${files}"
            -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
    DEPENDS ${ARGN} ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
    COMMENT "Embedding ${prefix}*"
    VERBATIM)
endfunction()
file(GLOB MIGRATIONS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/db/migrations/*.sql)
droptest_embed(${CMAKE_BINARY_DIR}/migrations.c store_migration_ ${MIGRATIONS})
file(GLOB LUA_LIBRARY CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lua/droptest/*.lua)
droptest_embed(${CMAKE_BINARY_DIR}/lua_library.c droptest_lua_ ${LUA_LIBRARY})

add_library(droptest_store STATIC db/store.c db/histcodec.c db/report.c db/headline.c db/plot.c db/outfile.c db/merge.c db/diff.c ${CMAKE_BINARY_DIR}/migrations.c)
target_include_directories(droptest_store PUBLIC db PRIVATE db/raw)
target_compile_definitions(droptest_store PUBLIC _POSIX_C_SOURCE=200809L
  DROPTEST_VERSION="${PROJECT_VERSION}")
target_link_libraries(droptest_store PUBLIC droptest_core PkgConfig::SQLITE PkgConfig::NETTLE
  PkgConfig::PLPLOT
  ${CJSON_LIBRARIES})
target_include_directories(droptest_store PUBLIC ${CJSON_INCLUDE_DIRS})

# lua/: the host, the sandbox and the gear-file loader.
add_library(droptest_host STATIC lua/sandbox.c lua/fields.c lua/pool.c lua/gearfile.c lua/rigfile.c lua/ldroptest.c lua/lbench.c lua/mapfile.c lua/campaign.c lua/progress.c lua/calibrun.c lua/benchtest.c lua/verb_diff.c lua/verb_check.c
  lua/verb_simulate.c lua/verb_sql.c lua/verb_report.c lua/verb_run.c lua/verb_plot.c lua/verb_merge.c lua/verb_emulate.c lua/verb_slurm.c lua/htmlpdf.c
  ${CMAKE_BINARY_DIR}/lua_library.c)
target_include_directories(droptest_host PUBLIC lua)
target_compile_definitions(droptest_host PUBLIC _POSIX_C_SOURCE=200809L
  DROPTEST_VERSION="${PROJECT_VERSION}")
target_link_libraries(droptest_host PUBLIC droptest_core droptest_store PkgConfig::LUA
  ${CJSON_LIBRARIES})
target_include_directories(droptest_host PUBLIC ${CJSON_INCLUDE_DIRS})

# The store's connection (db/raw/store_raw.h) for the sql verb alone: any other file of lua/
# that writes SQL does not compile.
set_source_files_properties(lua/verb_sql.c PROPERTIES
  INCLUDE_DIRECTORIES ${PROJECT_SOURCE_DIR}/db/raw)

add_executable(droptest lua/main.c)
target_link_libraries(droptest PRIVATE droptest_host)

enable_testing()
add_subdirectory(tests)
